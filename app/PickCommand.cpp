// terracast pick: what the rays of some pixels hit (lon, lat, elevation, CRS x/y,
// distance), the values render --georef writes for those pixels.
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include <terracast/core/Picking.h>
#include <terracast/io/MappedFile.h>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

struct PickOptions {
    DatasetOptions dataset;
    ViewOptions view;
    CameraFileOption cameraFile;
    std::vector<std::string> pixels;
    std::string traversal = "pyramid";
};

struct PixelIndex {
    int x, y;
};

PixelIndex parsePixel(const std::string& text, int width, int height) {
    const auto v = parseNumbers(text, "--pixel");
    if (v.size() != 2 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]))
        throw UserError{"--pixel '" + text + "': expected X,Y pixel indices (integers)"};
    if (v[0] < 0 || v[1] < 0 || v[0] >= width || v[1] >= height)
        throw UserError{"--pixel '" + text + "': outside the " + std::to_string(width) + "x" +
                        std::to_string(height) + " image (x in 0.." + std::to_string(width - 1) +
                        ", y in 0.." + std::to_string(height - 1) + ")"};
    return {int(v[0]), int(v[1])};
}

using Json = nlohmann::ordered_json;  ///< keys in the order they are set

Json toJson(const PixelIndex& p, const std::optional<SurfacePoint>& s) {
    Json j = Json::object();
    j["pixel"] = {p.x, p.y};
    if (!s) {
        j["sky"] = true;
        return j;
    }
    j["lon"] = s->lonDeg;
    j["lat"] = s->latDeg;
    j["elevation"] = s->elevation;
    j["x"] = s->crs.x;
    j["y"] = s->crs.y;
    j["distance"] = s->distanceMeters;
    return j;
}

void run(const PickOptions& o, const std::optional<CameraSpec>& fileSpec) {
    const TraversalMode mode = parseMode(o.traversal);
    const auto [width, height] = o.view.imageSize();
    std::vector<PixelIndex> pixels;
    for (const std::string& text : o.pixels) pixels.push_back(parsePixel(text, width, height));

    const io::Dataset dataset = o.dataset.open();
    const CameraSpec spec = fileSpec ? *fileSpec : o.view.spec();
    const Terrain terrain = o.view.terrain(dataset);
    const World world = dataset.world(terrain);
    const GeodeticPose pose = resolvePose(dataset, terrain, world, spec, width, height);
    const Camera camera = cameraFromPose(world, pose, spec.fovDeg, width, height);

    Json out = Json::array();
    if (usesStartDistances(mode)) {
        // The whole frame with GPU start points: the same hits as the CPU walks.
        FrameLoop loop = openFrameLoop(terrain, mode, gpu::BoxChoice{});
        const HitBuffer hits = orUserError(loop.castOne(camera));
        for (const PixelIndex& p : pixels) {
            const std::size_t k = std::size_t(p.y) * std::size_t(width) + std::size_t(p.x);
            out.push_back(
                toJson(p, surfacePoint(terrain, world, camera, p.x + 0.5, p.y + 0.5, hits.hits[k],
                                       hits.hitRays.empty() ? nullptr : &hits.hitRays[k])));
        }
    } else {
        const Traversal traversal = cpuWalk(mode);
        for (const PixelIndex& p : pixels)
            out.push_back(
                toJson(p, pickImagePoint(terrain, world, camera, p.x + 0.5, p.y + 0.5, traversal)));
    }
    if (auto ok = io::checkMappedFiles(); !ok) throw UserError{ok.error()};
    std::printf("%s\n", out.dump(2).c_str());
}

}  // namespace

void addPickCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "pick", "print what pixels' rays hit: lon, lat, elevation, CRS x/y, distance (JSON)");
    auto o = std::make_shared<PickOptions>();
    o->dataset.add(*cmd);
    o->view.add(*cmd);
    o->cameraFile.add(*cmd);
    cmd->add_option("--pixel", o->pixels,
                    "X,Y: pixel indices from the top-left (the ray through the pixel centre); "
                    "repeat for more pixels")
        ->required()
        ->allow_extra_args(false);
    cmd->add_option("--traversal", o->traversal,
                    "grid | pyramid | raster | raster+pyramid (the hits are the same)")
        ->capture_default_str();
    cmd->callback([o, cmd] {
        PickOptions options = *o;
        const auto fileSpec = options.cameraFile.apply(*cmd, options.view);
        run(options, fileSpec);
    });
}

}  // namespace terracast::app
