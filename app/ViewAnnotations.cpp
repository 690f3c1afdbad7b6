#include "ViewAnnotations.h"

#include <cstdio>

#include <GeographicLib/Geodesic.hpp>
#include <nlohmann/json.hpp>

#include <terracast/core/HeightField.h>
#include <terracast/core/Labels.h>
#include <terracast/core/Peaks.h>
#include <terracast/core/ViewshedOverlay.h>
#include <terracast/io/PointLayer.h>
#include <terracast/io/TextFile.h>

#include "Observers.h"
#include "Options.h"

namespace terracast::app {

void AnnotationOptions::add(CLI::App& cmd) {
    cmd.add_option("--viewshed-from", viewshedFrom,
                   "LAT,LON[,HEIGHT]: tint what an observer there sees (height above the ground, "
                   "default 1.7 m); what it does not see is dimmed");
    cmd.add_option("--labels", labels,
                   "label the points of a point file (any OGR point layer) that the camera sees");
    cmd.add_option("--label-field", labelField, "--labels: the field holding each point's name")
        ->capture_default_str();
    cmd.add_option("--peaks", peaksProminence,
                   "label the summits of the DEM with at least this topographic prominence "
                   "(metres) that the camera sees");
    cmd.add_option("--labels-out", labelsOut,
                   "write the labelled points as GeoJSON (name, pixel, distance, azimuth)");
    cmd.add_option("--label-size", labelSizePx, "label text height in pixels")
        ->capture_default_str();
}

namespace {
std::string metres(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f m", v);
    return buf;
}
}  // namespace

ViewAnnotations::ViewAnnotations(const AnnotationOptions& options, const io::Dataset& dataset,
                                 const Terrain& viewTerrain, const World& viewWorld)
    : _options(options), _dataset(dataset), _viewTerrain(viewTerrain), _viewWorld(viewWorld) {
    if (!options.labelsOut.empty() && options.labels.empty() && !(options.peaksProminence > 0))
        throw UserError{"--labels-out needs --labels FILE or --peaks PROMINENCE"};
    if (!(options.peaksProminence >= 0.0 && options.peaksProminence < 1e5))
        throw UserError{"--peaks must be a prominence in metres, more than 0"};
    if (options.labelSizePx < 6 || options.labelSizePx > 200)
        throw UserError{"--label-size must be 6 to 200 pixels"};
    _real = viewTerrain;
    _real.frame.exaggeration = 1.0;
    _realWorld = dataset.world(_real);
    if (!options.viewshedFrom.empty()) {
        const auto v = parseNumbers(options.viewshedFrom, "--viewshed-from");
        if (v.size() != 2 && v.size() != 3)
            throw UserError{"--viewshed-from '" + options.viewshedFrom +
                            "': expected LAT,LON or LAT,LON,HEIGHT"};
        const Observer o = placeObserver(dataset, _real, *_realWorld, v[0], v[1],
                                         v.size() == 3 ? v[2] : 1.7,
                                         "--viewshed-from '" + options.viewshedFrom + "'");
        _observer = pointAboveGround(_real, *_realWorld, o.grid, o.heightMeters);
    }
    auto addPlace = [&](glm::dvec2 grid, std::string text) {
        const auto ground = surfaceHeight(viewTerrain.heights, grid.x, grid.y);
        if (!ground) return;
        Place p;
        p.world = viewWorld.worldFromGrid(glm::dvec3(grid, *ground));
        const glm::dvec3 llh = viewWorld.lonLatHeightFromWorld(p.world);
        p.lonDeg = llh.x;
        p.latDeg = llh.y;
        p.elevation = *ground;
        p.text = std::move(text);
        _places.push_back(std::move(p));
    };
    if (!options.labels.empty()) {
        io::PointLayerOptions read;
        read.nameField = options.labelField;
        auto points = io::readPointLayer(options.labels, read);
        if (!points) throw UserError{points.error()};
        for (const io::NamedPoint& p : points.value()) {
            const glm::dvec3 g = viewWorld.gridFromWorld(
                viewWorld.worldFromLonLatHeight(glm::dvec3(p.lonDeg, p.latDeg, 0.0)));
            addPlace(glm::dvec2(g), p.name);  // points off the DEM or over holes: skipped
        }
    }
    if (options.peaksProminence > 0) {
        for (const Peak& k : findPeaks(viewTerrain.heights, options.peaksProminence))
            addPlace(glm::dvec2(k.i, k.j), metres(k.height));
    }
    if (!_places.empty() || _observer) _holes.emplace(viewTerrain.heights);
    if (!_places.empty()) {
        auto font = io::defaultLabelFont(options.labelSizePx);
        if (!font) throw UserError{font.error()};
        _font = font.value();
    }
}

void ViewAnnotations::apply(RgbImage& image, const Camera& camera, const HitBuffer& hits,
                            io::OutputSet* outputs) {
    if (_observer) {
        const ViewshedTintStats s =
            tintViewshed(image, _viewTerrain, camera, hits, _real, *_realWorld, *_observer);
        std::fprintf(stderr, "terracast: viewshed overlay: %.1f%% of the terrain in view is seen\n",
                     s.pixels ? 100.0 * double(s.visible) / double(s.pixels) : 0.0);
    }
    if (_places.empty()) return;
    std::vector<glm::dvec3> points;
    for (const Place& p : _places) points.push_back(p.world);
    const std::vector<SeenPoint> seen =
        pointsInView(_viewTerrain, *_holes, _viewWorld, camera, points);
    // Nearest first for file points would crowd the foreground; keep the file's (or
    // the prominence's) order, which is the caller's priority.
    std::vector<LabelRequest> requests;
    std::vector<std::string> texts(_places.size());
    for (const SeenPoint& s : seen) {
        texts[s.index] = _places[s.index].text;
        const glm::ivec2 size = io::labelTextSize(*_font, texts[s.index]);
        requests.push_back({s.index, s.pixel, size.x, size.y});
    }
    const std::vector<LabelBox> boxes = placeLabels(requests, image.width, image.height);
    if (auto ok = io::drawLabels(image, boxes, texts, *_font); !ok) throw UserError{ok.error()};
    std::fprintf(stderr, "terracast: labels: %zu points, %zu in view and seen, %zu labelled\n",
                 _places.size(), seen.size(), boxes.size());
    if (_options.labelsOut.empty() || !outputs) return;

    // The camera's own position, for distance and azimuth.
    const glm::dvec3 cam = _viewWorld.lonLatHeightFromWorld(camera.position);
    nlohmann::ordered_json features = nlohmann::ordered_json::array();
    std::vector<bool> labelled(_places.size(), false);
    for (const LabelBox& b : boxes) labelled[b.index] = true;
    for (const SeenPoint& s : seen) {
        const Place& p = _places[s.index];
        double geodesic = 0, azimuth = 0, back = 0;
        GeographicLib::Geodesic::WGS84().Inverse(cam.y, cam.x, p.latDeg, p.lonDeg, geodesic,
                                                 azimuth, back);
        if (azimuth < 0) azimuth += 360.0;
        nlohmann::ordered_json f;
        f["type"] = "Feature";
        f["geometry"] = {{"type", "Point"}, {"coordinates", {p.lonDeg, p.latDeg, p.elevation}}};
        f["properties"] = {{"name", p.text},
                           {"pixel", {s.pixel.x, s.pixel.y}},
                           {"distance_m", s.distanceMeters},
                           {"geodesic_m", geodesic},
                           {"azimuth_deg", azimuth},
                           {"elevation_m", p.elevation},
                           {"labelled", bool(labelled[s.index])}};
        features.push_back(f);
    }
    const nlohmann::ordered_json doc = {{"type", "FeatureCollection"}, {"features", features}};
    if (auto ok = io::stageTextFile(*outputs, _options.labelsOut, doc.dump(2) + "\n",
                                    "the label list");
        !ok)
        throw UserError{ok.error()};
}

}  // namespace terracast::app
