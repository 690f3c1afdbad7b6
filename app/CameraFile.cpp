#include "CameraFile.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <terracast/io/ImageCamera.h>
#include <terracast/io/InputFile.h>
#include <terracast/io/TextFile.h>

namespace terracast::app {

namespace fs = std::filesystem;
using nlohmann::json;

CameraRecord cameraRecord(const io::Dataset& dataset, const Terrain& terrain,
                          const GeodeticPose& pose, double fovDeg, int width, int height) {
    const io::DatasetInfo& info = dataset.info();
    CameraRecord r;
    r.pose = pose;
    r.fovDeg = fovDeg;
    r.width = width;
    r.height = height;
    r.exaggeration = terrain.frame.exaggeration;
    r.earth = EarthModel{terrain.round(), terrain.refraction};
    for (const std::string& s : info.sources) {
        std::error_code ec;
        const fs::path abs = fs::absolute(s, ec);
        r.datasets.push_back(ec ? s : abs.lexically_normal().string());
    }
    r.crsName = info.crsName;
    r.epsg = info.epsg;
    r.crsWkt = info.crsWkt;
    r.heightUnit = info.heightUnit;
    return r;
}

std::string cameraJson(const CameraRecord& r, int indent, bool withWkt) {
    // nlohmann writes doubles in the shortest form that reads back to the same bits.
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    j["lat"] = r.pose.latDeg;
    j["lon"] = r.pose.lonDeg;
    j["height"] = r.pose.heightMeters;
    j["heading"] = r.pose.headingDeg;
    j["pitch"] = r.pose.pitchDeg;
    j["roll"] = r.pose.rollDeg;
    j["fov"] = r.fovDeg;
    j["size"] = {r.width, r.height};
    j["exaggeration"] = r.exaggeration;
    if (r.earth) {
        j["earth"] = r.earth->round ? "round" : "flat";
        j["refraction"] = r.earth->refraction;
    }
    j["datasets"] = r.datasets;
    nlohmann::ordered_json crs = nlohmann::ordered_json::object();
    crs["name"] = r.crsName;
    crs["epsg"] = r.epsg ? nlohmann::ordered_json(*r.epsg) : nlohmann::ordered_json(nullptr);
    if (withWkt) crs["wkt"] = r.crsWkt;
    j["crs"] = crs;
    j["height_unit"] = r.heightUnit;
    if (!r.image.empty()) j["image"] = r.image;
    return j.dump(indent);
}

void writeCameraFile(const std::string& path, const CameraRecord& record) {
    if (auto ok = io::writeTextFile(path, cameraJson(record) + "\n", "the camera file"); !ok)
        throw UserError{ok.error()};
}

void stageCameraFile(io::OutputSet& outputs, const std::string& path, const CameraRecord& record) {
    if (auto ok = io::stageTextFile(outputs, path, cameraJson(record) + "\n", "the camera file");
        !ok)
        throw UserError{ok.error()};
}

namespace {

double number(const json& j, const char* key, const std::string& where) {
    if (!j.contains(key)) throw UserError{where + ": missing \"" + key + "\""};
    if (!j[key].is_number()) throw UserError{where + ": \"" + key + "\" must be a number"};
    return j[key].get<double>();
}

/// Whether the file starts like JSON (else it may be an image with a camera).
bool looksLikeJson(const std::string& path) {
    auto fd = io::openRegularInput(path, "a camera file");
    if (!fd) throw UserError{fd.error()};
    char head[256];
    const ssize_t n = ::read(fd->get(), head, sizeof head);
    for (ssize_t k = 0; k < n; ++k) {
        if (head[k] == ' ' || head[k] == '\t' || head[k] == '\r' || head[k] == '\n') continue;
        return head[k] == '{' || head[k] == '[';
    }
    return n <= 0;  // empty: read as JSON, which says it is not
}

}  // namespace

CameraRecord readCameraFile(const std::string& path) {
    // A regular file (never a FIFO or /dev/zero); JSON of at most io::kMaxTextInputBytes.
    std::string text;
    if (looksLikeJson(path)) {
        auto read = io::readTextInput(path, "a camera file");
        if (!read) throw UserError{read.error()};
        text = std::move(read).value();
    } else {
        // Not JSON: an image terracast rendered carries its camera in its metadata.
        auto fromImage = io::readImageCamera(path);
        if (!fromImage)
            throw UserError{path + ": neither a camera JSON file nor an image with a camera (" +
                            fromImage.error() + ")"};
        text = std::move(fromImage).value();
    }
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) throw UserError{path + ": not valid JSON"};
    if (!j.is_object() || j.contains("cameras"))
        throw UserError{path + ": expected one camera object (a camera path goes to --path)"};
    if (j.contains("look_at"))
        throw UserError{path + ": --camera-file needs the geodetic form (lat, lon, height, ...)"};
    CameraRecord r;
    r.pose.latDeg = number(j, "lat", path);
    r.pose.lonDeg = number(j, "lon", path);
    r.pose.heightMeters = number(j, "height", path);
    r.pose.headingDeg = j.contains("heading") ? number(j, "heading", path) : 0.0;
    r.pose.pitchDeg = j.contains("pitch") ? number(j, "pitch", path) : 0.0;
    r.pose.rollDeg = j.contains("roll") ? number(j, "roll", path) : 0.0;
    r.fovDeg = j.contains("fov") ? number(j, "fov", path) : 45.0;
    r.exaggeration = j.contains("exaggeration") ? number(j, "exaggeration", path) : 1.0;
    if (j.contains("size")) {
        const json& s = j["size"];
        if (!s.is_array() || s.size() != 2 || !s[0].is_number_integer() ||
            !s[1].is_number_integer())
            throw UserError{path + ": \"size\" must be [WIDTH, HEIGHT] in pixels"};
        r.width = s[0].get<int>();
        r.height = s[1].get<int>();
    }
    if (j.contains("earth")) {
        if (!j["earth"].is_string() || (j["earth"] != "round" && j["earth"] != "flat"))
            throw UserError{path + ": \"earth\" must be \"round\" or \"flat\""};
        EarthModel earth;
        earth.round = j["earth"] == "round";
        earth.refraction = j.contains("refraction") ? number(j, "refraction", path) : 0.13;
        r.earth = earth;
    }
    if (j.contains("datasets") && j["datasets"].is_array())
        for (const json& d : j["datasets"])
            if (d.is_string()) r.datasets.push_back(d.get<std::string>());
    if (j.contains("image") && j["image"].is_string()) r.image = j["image"].get<std::string>();
    return r;
}

void CameraFileOption::add(CLI::App& cmd) {
    cmd.add_option("--camera-file", path,
                   "reproduce a view: a view.camera.json of render --georef, or an image "
                   "terracast rendered (pose, fov, size, exaggeration; --fov/--size/"
                   "--exaggeration override)");
}

std::optional<CameraSpec> CameraFileOption::apply(const CLI::App& cmd, ViewOptions& view) const {
    if (path.empty()) return std::nullopt;
    for (const char* other : {"--camera", "--look-at", "--range", "--heading", "--pitch"})
        if (cmd.count(other) > 0)
            throw UserError{std::string("--camera-file and ") + other +
                            " both place the camera: give one"};
    const CameraRecord r = readCameraFile(path);
    if (cmd.count("--fov") == 0) view.fovDeg = r.fovDeg;
    if (cmd.count("--exaggeration") == 0) view.exaggeration = r.exaggeration;
    if (r.earth) {
        if (cmd.count("--earth") == 0) view.earth.earth = r.earth->round ? "round" : "flat";
        if (cmd.count("--refraction") == 0) view.earth.refraction = r.earth->refraction;
    }
    if (cmd.count("--size") == 0 && r.width > 0 && r.height > 0)
        view.size = std::to_string(r.width) + "x" + std::to_string(r.height);
    CameraSpec spec;
    spec.pose = r.pose;
    spec.fovDeg = view.fovDeg;
    return spec;
}

}  // namespace terracast::app
