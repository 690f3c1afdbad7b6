#include <nlohmann/json.hpp>

#include <terracast/io/InputFile.h>

#include "Options.h"

namespace terracast::app {

namespace {

using nlohmann::json;

double number(const json& j, const char* key, const std::string& where) {
    if (!j.contains(key)) throw UserError{where + ": missing \"" + key + "\""};
    if (!j[key].is_number()) throw UserError{where + ": \"" + key + "\" must be a number"};
    return j[key].get<double>();
}

double numberOr(const json& j, const char* key, double fallback, const std::string& where) {
    return j.contains(key) ? number(j, key, where) : fallback;
}

CameraSpec parseEntry(const json& e, double defaultFov, const std::string& where) {
    if (!e.is_object()) throw UserError{where + ": a camera must be a JSON object"};
    CameraSpec spec;
    spec.fovDeg = numberOr(e, "fov", defaultFov, where);
    if (e.contains("look_at")) {
        const json& f = e["look_at"];
        if (!f.is_object())
            throw UserError{where + ": \"look_at\" must be an object {lat, lon[, height]}"};
        OrbitPose orbit;
        orbit.latDeg = number(f, "lat", where + ".look_at");
        orbit.lonDeg = number(f, "lon", where + ".look_at");
        if (f.contains("height")) orbit.heightMeters = number(f, "height", where + ".look_at");
        orbit.rangeMeters = number(e, "range", where);
        if (!(orbit.rangeMeters > 0.0)) throw UserError{where + ": \"range\" must be positive"};
        orbit.headingDeg = numberOr(e, "heading", 0.0, where);
        orbit.pitchDeg = numberOr(e, "pitch", -35.0, where);
        spec.orbit = orbit;
    } else {
        GeodeticPose pose;
        pose.latDeg = number(e, "lat", where);
        pose.lonDeg = number(e, "lon", where);
        pose.heightMeters = number(e, "height", where);
        pose.headingDeg = numberOr(e, "heading", 0.0, where);
        pose.pitchDeg = numberOr(e, "pitch", 0.0, where);
        pose.rollDeg = numberOr(e, "roll", 0.0, where);
        spec.pose = pose;
    }
    return spec;
}

}  // namespace

std::vector<CameraSpec> readCameraPath(const std::string& path, double defaultFovDeg) {
    // A regular file of at most io::kMaxTextInputBytes: never a FIFO or /dev/zero.
    auto text = io::readTextInput(path, "a camera path file");
    if (!text) throw UserError{text.error()};
    const json doc = json::parse(text.value(), nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) throw UserError{path + ": not valid JSON"};
    const json* list = &doc;
    if (doc.is_object() && doc.contains("cameras")) list = &doc["cameras"];
    // One camera object (e.g. a view.camera.json of render --georef) is a path of one.
    json single;
    if (doc.is_object() && !doc.contains("cameras")) {
        single = json::array({doc});
        list = &single;
    }
    if (!list->is_array())
        throw UserError{path + ": expected a JSON list of cameras or {\"cameras\": [...]}"};
    if (list->empty()) throw UserError{path + ": the camera list is empty"};
    if (list->size() > 100000) throw UserError{path + ": more than 100000 cameras"};
    std::vector<CameraSpec> specs;
    for (std::size_t k = 0; k < list->size(); ++k)
        specs.push_back(
            parseEntry((*list)[k], defaultFovDeg, path + ": camera " + std::to_string(k)));
    return specs;
}

}  // namespace terracast::app
