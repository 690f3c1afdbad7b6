#include "ViewAnnotations.h"

#include <cstdio>

#include <GeographicLib/Geodesic.hpp>
#include <nlohmann/json.hpp>

#include <terracast/core/ViewshedOverlay.h>
#include <terracast/io/TextFile.h>

#include "Observers.h"
#include "Options.h"

namespace terracast::app {

void AnnotationOptions::add(CLI::App& cmd) {
    cmd.add_option("--viewshed-from", viewshedFrom,
                   "LAT,LON[,HEIGHT]: tint what an observer there sees (height above the ground, "
                   "default 1.7 m); what it does not see is dimmed");
    labels.add(cmd);
    cmd.add_option("--labels-out", labelsOut,
                   "write the labelled points as GeoJSON (name, pixel, distance, azimuth)");
}

ViewAnnotations::ViewAnnotations(const AnnotationOptions& options, const io::Dataset& dataset,
                                 const Terrain& viewTerrain, const World& viewWorld)
    : _options(options), _dataset(dataset), _viewTerrain(viewTerrain), _viewWorld(viewWorld) {
    if (!options.labelsOut.empty() && !options.labels.any())
        throw UserError{"--labels-out needs --labels FILE or --peaks PROMINENCE"};
    _real = viewTerrain;
    _real.frame.exaggeration = 1.0;
    _realWorld = dataset.world(_real);
    if (!options.viewshedFrom.empty()) {
        const auto v = parseNumbers(options.viewshedFrom, "--viewshed-from");
        if (v.size() != 2 && v.size() != 3)
            throw UserError{"--viewshed-from '" + options.viewshedFrom +
                            "': expected LAT,LON or LAT,LON,HEIGHT"};
        const Observer o =
            placeObserver(dataset, _real, *_realWorld, v[0], v[1], v.size() == 3 ? v[2] : 1.7,
                          "--viewshed-from '" + options.viewshedFrom + "'");
        _observer = pointAboveGround(_real, *_realWorld, o.grid, o.heightMeters);
    }
    // Built even with neither --labels nor --peaks: it checks --peaks and --label-size.
    _labels.emplace(options.labels, viewTerrain, viewWorld);
}

void ViewAnnotations::apply(RgbImage& image, const Camera& camera, const HitBuffer& hits,
                            io::OutputSet* outputs) {
    if (_observer) {
        const ViewshedTintStats s =
            tintViewshed(image, _viewTerrain, camera, hits, _real, *_realWorld, *_observer);
        std::fprintf(stderr, "terracast: viewshed overlay: %.1f%% of the terrain in view is seen\n",
                     s.pixels ? 100.0 * double(s.visible) / double(s.pixels) : 0.0);
    }
    if (_labels->places().empty()) return;
    const ViewLabels::Drawn drawn = _labels->draw(image, _viewTerrain, _viewWorld, camera);
    std::fprintf(stderr, "terracast: labels: %zu points, %zu in view and seen, %zu labelled\n",
                 _labels->places().size(), drawn.seen.size(), drawn.boxes.size());
    if (_options.labelsOut.empty() || !outputs) return;

    // The camera's own position, for distance and azimuth.
    const glm::dvec3 cam = _viewWorld.lonLatHeightFromWorld(camera.position);
    nlohmann::ordered_json features = nlohmann::ordered_json::array();
    std::vector<bool> labelled(_labels->places().size(), false);
    for (const LabelBox& b : drawn.boxes) labelled[b.index] = true;
    for (const SeenPoint& s : drawn.seen) {
        const ViewLabels::Place& p = _labels->places()[s.index];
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
    if (auto ok =
            io::stageTextFile(*outputs, _options.labelsOut, doc.dump(2) + "\n", "the label list");
        !ok)
        throw UserError{ok.error()};
}

}  // namespace terracast::app
