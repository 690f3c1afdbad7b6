#include <terracast/io/CameraFile.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <terracast/io/ImageCamera.h>
#include <terracast/io/InputFile.h>
#include <terracast/io/TextFile.h>

namespace terracast::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// What the parsers below stop with; the public functions return its message.
struct BadCamera {
    std::string message;
};

double number(const json& j, const char* key, const std::string& where) {
    if (!j.contains(key)) throw BadCamera{where + ": missing \"" + key + "\""};
    if (!j[key].is_number()) throw BadCamera{where + ": \"" + key + "\" must be a number"};
    return j[key].get<double>();
}

double numberOr(const json& j, const char* key, double fallback, const std::string& where) {
    return j.contains(key) ? number(j, key, where) : fallback;
}

/// The geodetic camera form: lat, lon and height required, heading, pitch and roll 0
/// when absent.
GeodeticPose parsePose(const json& j, const std::string& where) {
    GeodeticPose pose;
    pose.latDeg = number(j, "lat", where);
    pose.lonDeg = number(j, "lon", where);
    pose.heightMeters = number(j, "height", where);
    pose.headingDeg = numberOr(j, "heading", 0.0, where);
    pose.pitchDeg = numberOr(j, "pitch", 0.0, where);
    pose.rollDeg = numberOr(j, "roll", 0.0, where);
    return pose;
}

/// One camera of a path: geodetic, or an orbit viewpoint with "look_at".
CameraSpec parseEntry(const json& e, double defaultFov, const std::string& where) {
    if (!e.is_object()) throw BadCamera{where + ": a camera must be a JSON object"};
    CameraSpec spec;
    spec.fovDeg = numberOr(e, "fov", defaultFov, where);
    if (e.contains("look_at")) {
        const json& f = e["look_at"];
        if (!f.is_object())
            throw BadCamera{where + ": \"look_at\" must be an object {lat, lon[, height]}"};
        OrbitPose orbit;
        orbit.latDeg = number(f, "lat", where + ".look_at");
        orbit.lonDeg = number(f, "lon", where + ".look_at");
        if (f.contains("height")) orbit.heightMeters = number(f, "height", where + ".look_at");
        orbit.rangeMeters = number(e, "range", where);
        if (!(orbit.rangeMeters > 0.0)) throw BadCamera{where + ": \"range\" must be positive"};
        orbit.headingDeg = numberOr(e, "heading", 0.0, where);
        orbit.pitchDeg = numberOr(e, "pitch", -35.0, where);
        spec.orbit = orbit;
    } else {
        spec.pose = parsePose(e, where);
    }
    return spec;
}

/// Whether the file starts like JSON (else it may be an image with a camera).
Result<bool> looksLikeJson(const std::string& path) {
    auto fd = openRegularInput(path, "a camera file");
    if (!fd) return Result<bool>::failure(fd.error());
    char head[256];
    const ssize_t n = ::read(fd->get(), head, sizeof head);
    for (ssize_t k = 0; k < n; ++k) {
        if (head[k] == ' ' || head[k] == '\t' || head[k] == '\r' || head[k] == '\n') continue;
        return head[k] == '{' || head[k] == '[';
    }
    return n <= 0;  // empty: read as JSON, which says it is not
}

CameraRecord parseRecord(const json& j, const std::string& path) {
    if (!j.is_object() || j.contains("cameras"))
        throw BadCamera{path + ": expected one camera object (a camera path goes to --path)"};
    if (j.contains("look_at"))
        throw BadCamera{path + ": --camera-file needs the geodetic form (lat, lon, height, ...)"};
    CameraRecord r;
    r.pose = parsePose(j, path);
    r.fovDeg = numberOr(j, "fov", 45.0, path);
    r.exaggeration = numberOr(j, "exaggeration", 1.0, path);
    if (j.contains("size")) {
        const json& s = j["size"];
        if (!s.is_array() || s.size() != 2 || !s[0].is_number_integer() ||
            !s[1].is_number_integer())
            throw BadCamera{path + ": \"size\" must be [WIDTH, HEIGHT] in pixels"};
        r.width = s[0].get<int>();
        r.height = s[1].get<int>();
    }
    if (j.contains("earth")) {
        if (!j["earth"].is_string() || (j["earth"] != "round" && j["earth"] != "flat"))
            throw BadCamera{path + ": \"earth\" must be \"round\" or \"flat\""};
        EarthModel earth;
        earth.round = j["earth"] == "round";
        earth.refraction = numberOr(j, "refraction", 0.13, path);
        r.earth = earth;
    }
    if (j.contains("datasets") && j["datasets"].is_array())
        for (const json& d : j["datasets"])
            if (d.is_string()) r.datasets.push_back(d.get<std::string>());
    if (j.contains("image") && j["image"].is_string()) r.image = j["image"].get<std::string>();
    return r;
}

}  // namespace

CameraRecord cameraRecord(const Dataset& dataset, const Terrain& terrain, const GeodeticPose& pose,
                          double fovDeg, int width, int height) {
    const DatasetInfo& info = dataset.info();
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

Status writeCameraFile(const std::string& path, const CameraRecord& record) {
    return writeTextFile(path, cameraJson(record) + "\n", "the camera file");
}

Status stageCameraFile(OutputSet& outputs, const std::string& path, const CameraRecord& record) {
    return stageTextFile(outputs, path, cameraJson(record) + "\n", "the camera file");
}

Result<CameraRecord> readCameraFile(const std::string& path) {
    using R = Result<CameraRecord>;
    // A regular file (never a FIFO or /dev/zero); JSON of at most kMaxTextInputBytes.
    const auto isJson = looksLikeJson(path);
    if (!isJson) return R::failure(isJson.error());
    std::string text;
    if (isJson.value()) {
        auto read = readTextInput(path, "a camera file");
        if (!read) return R::failure(read.error());
        text = std::move(read).value();
    } else {
        // Not JSON: an image terracast rendered carries its camera in its metadata.
        auto fromImage = readImageCamera(path);
        if (!fromImage)
            return R::failure(path + ": neither a camera JSON file nor an image with a camera (" +
                              fromImage.error() + ")");
        text = std::move(fromImage).value();
    }
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) return R::failure(path + ": not valid JSON");
    try {
        return parseRecord(j, path);
    } catch (const BadCamera& e) {
        return R::failure(e.message);
    }
}

Result<std::vector<CameraSpec>> readCameraPath(const std::string& path, double defaultFovDeg) {
    using R = Result<std::vector<CameraSpec>>;
    // A regular file of at most kMaxTextInputBytes: never a FIFO or /dev/zero.
    auto text = readTextInput(path, "a camera path file");
    if (!text) return R::failure(text.error());
    const json doc = json::parse(text.value(), nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) return R::failure(path + ": not valid JSON");
    const json* list = &doc;
    if (doc.is_object() && doc.contains("cameras")) list = &doc["cameras"];
    // One camera object (e.g. a view.camera.json of render --georef) is a path of one.
    json single;
    if (doc.is_object() && !doc.contains("cameras")) {
        single = json::array({doc});
        list = &single;
    }
    if (!list->is_array())
        return R::failure(path + ": expected a JSON list of cameras or {\"cameras\": [...]}");
    if (list->empty()) return R::failure(path + ": the camera list is empty");
    if (list->size() > 100000) return R::failure(path + ": more than 100000 cameras");
    std::vector<CameraSpec> specs;
    try {
        for (std::size_t k = 0; k < list->size(); ++k)
            specs.push_back(
                parseEntry((*list)[k], defaultFovDeg, path + ": camera " + std::to_string(k)));
    } catch (const BadCamera& e) {
        return R::failure(e.message);
    }
    return specs;
}

}  // namespace terracast::io
