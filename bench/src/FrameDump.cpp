#include <terracast/bench/FrameDump.h>

#include <cstring>

#include <nlohmann/json.hpp>

#include <terracast/io/InputFile.h>
#include <terracast/io/OutputSet.h>
#include <terracast/io/TextFile.h>

namespace terracast::bench {

namespace {

using nlohmann::json;

json vec3(const glm::dvec3& v) { return json::array({v.x, v.y, v.z}); }
glm::dvec3 vec3(const json& j) { return {j.at(0).get<double>(), j.at(1), j.at(2)}; }

}  // namespace

Status writeFrameDump(const std::string& dir, const std::string& name, const FrameDump& dump) {
    const Camera& c = dump.camera;
    const GridFrame& f = dump.frame;
    json j;
    j["cache"] = dump.cachePath;
    j["frame"] = {
        {"xy_from_grid",
         {f.xyFromGrid[0][0], f.xyFromGrid[0][1], f.xyFromGrid[1][0], f.xyFromGrid[1][1]}},
        {"xy_offset", {f.xyOffset.x, f.xyOffset.y}},
        {"exaggeration", f.exaggeration}};
    j["camera"] = {{"position", vec3(c.position)},
                   {"forward", vec3(c.forward)},
                   {"right", vec3(c.right)},
                   {"up", vec3(c.up)},
                   {"fov_y_deg", c.fovYDeg},
                   {"width", c.width},
                   {"height", c.height}};
    const std::string base = dir + "/" + name;
    io::OutputSet outputs;
    if (auto ok = io::stageTextFile(outputs, base + ".json", j.dump(2) + "\n", "the frame dump");
        !ok)
        return ok;
    const auto& start = dump.startDistance;
    if (!start.empty())
        if (auto ok = io::stageTextFile(outputs, base + ".start.f32",
                                        std::string(reinterpret_cast<const char*>(start.data()),
                                                    start.size() * sizeof(float)),
                                        "the start distances");
            !ok)
            return ok;
    return outputs.commit();
}

Result<FrameDump> readFrameDump(const std::string& dir, const std::string& name,
                                bool withStartDistances) {
    using R = Result<FrameDump>;
    const std::string base = dir + "/" + name;
    auto text = io::readTextInput(base + ".json", "a frame dump");
    if (!text) return R::failure(text.error());
    const json j = json::parse(text.value(), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) return R::failure(base + ".json: not valid JSON");
    FrameDump d;
    try {
        d.cachePath = j.at("cache").get<std::string>();
        const auto& f = j.at("frame");
        const auto& m = f.at("xy_from_grid");
        d.frame.xyFromGrid = glm::dmat2(m.at(0).get<double>(), m.at(1), m.at(2), m.at(3));
        d.frame.xyOffset =
            glm::dvec2(f.at("xy_offset").at(0).get<double>(), f.at("xy_offset").at(1));
        d.frame.exaggeration = f.at("exaggeration");
        const auto& c = j.at("camera");
        d.camera.position = vec3(c.at("position"));
        d.camera.forward = vec3(c.at("forward"));
        d.camera.right = vec3(c.at("right"));
        d.camera.up = vec3(c.at("up"));
        d.camera.fovYDeg = c.at("fov_y_deg");
        d.camera.width = c.at("width");
        d.camera.height = c.at("height");
    } catch (const json::exception& e) {
        return R::failure(base + ".json: not a frame dump (" + e.what() + ")");
    }
    if (d.camera.width < 1 || d.camera.height < 1 || d.camera.width > 65536 ||
        d.camera.height > 65536)
        return R::failure(base + ".json: not a frame dump (image size)");
    if (withStartDistances) {
        const std::uint64_t bytes =
            std::uint64_t(d.camera.width) * std::uint64_t(d.camera.height) * sizeof(float);
        auto raw = io::readTextInput(base + ".start.f32", "the start distances", bytes);
        if (!raw || raw->size() != bytes)
            return R::failure(base + ".start.f32: missing or short (dump raster+pyramid)");
        d.startDistance.resize(std::size_t(bytes / sizeof(float)));
        std::memcpy(d.startDistance.data(), raw->data(), std::size_t(bytes));
    }
    return d;
}

}  // namespace terracast::bench
