#include "Observers.h"

#include <cmath>
#include <cstdio>

#include <terracast/core/HeightField.h>
#include <terracast/io/PointLayer.h>

#include "Options.h"

namespace terracast::app {

namespace {
std::string latLonText(double latDeg, double lonDeg) {
    char text[64];
    std::snprintf(text, sizeof text, "%.6f,%.6f", latDeg, lonDeg);
    return text;
}
}  // namespace

Observer placeObserver(const io::Dataset& dataset, const Terrain& terrain, const World& world,
                       double latDeg, double lonDeg, double heightMeters, const std::string& what) {
    if (!std::isfinite(latDeg) || !std::isfinite(lonDeg) || latDeg < -90 || latDeg > 90)
        throw UserError{what + ": not a latitude,longitude in degrees"};
    if (!(heightMeters >= 0.0 && heightMeters < 1e7))
        throw UserError{what + ": the height above the ground must be 0 or more metres (got " +
                        std::to_string(heightMeters) + ")"};
    glm::dvec3 grid =
        world.gridFromWorld(world.worldFromLonLatHeight(glm::dvec3(lonDeg, latDeg, 0.0)));
    // A sample's own longitude and latitude (a viewshed cell's centre, the DEM's
    // corner) come back a little off the sample: rounded, or through another tool's
    // transformation (gdaltransform's of a LAEA Europe cell centre was 3e-6 cells,
    // 8 cm, from terracast's). Taken as the sample, it lies on the DEM and on every
    // cell around it, as the viewshed's target does.
    constexpr double kOnSample = 1e-5;  // cells
    for (const int axis : {0, 1})
        if (const double near = std::round(grid[axis]); std::abs(grid[axis] - near) <= kOnSample)
            grid[axis] = near;
    const io::DatasetInfo& info = dataset.info();
    const auto& e = info.extentLonLat;
    char extent[160];
    std::snprintf(extent, sizeof extent, "lat %.4f..%.4f, lon %.4f..%.4f", e[1], e[3], e[0], e[2]);
    // The surface spans the sample centres: 0..width-1, 0..height-1.
    if (!std::isfinite(grid.x) || !std::isfinite(grid.y) || grid.x < 0 || grid.y < 0 ||
        grid.x > info.width - 1 || grid.y > info.height - 1)
        throw UserError{what + ": " + latLonText(latDeg, lonDeg) + " is outside the DEM (" +
                        extent + ")"};
    if (!surfaceHeight(terrain.heights, grid.x, grid.y))
        throw UserError{what + ": " + latLonText(latDeg, lonDeg) +
                        " is over a hole of the DEM (nodata there)"};
    Observer o;
    o.grid = glm::dvec2(grid);
    o.heightMeters = heightMeters;
    o.latDeg = latDeg;
    o.lonDeg = lonDeg;
    o.name = latLonText(latDeg, lonDeg);
    return o;
}

void ObserverOptions::add(CLI::App& cmd) {
    cmd.add_option("--observer", points,
                   "LAT,LON[,HEIGHT]: an observer (height above the ground, default "
                   "--observer-height); repeat for more")
        ->allow_extra_args(false);
    cmd.add_option("--observers", file,
                   "a point file of observers (any OGR point layer: CSV with lon/lat columns, "
                   "GeoJSON, GPKG, GPX waypoints, KML placemarks)");
    cmd.add_option("--height-field", heightField,
                   "--observers: the field holding each observer's height above the ground");
    cmd.add_option("--name-field", nameField, "--observers: the field naming each observer");
    cmd.add_option("--observer-height", heightMeters, "the observers' eye above the ground, metres")
        ->capture_default_str();
}

std::vector<Observer> ObserverOptions::resolve(const io::Dataset& dataset, const Terrain& terrain,
                                               const World& world) const {
    if (!(heightMeters >= 0.0 && heightMeters < 1e7))
        throw UserError{"--observer-height must be 0 or more metres"};
    if (!heightField.empty() && file.empty())
        throw UserError{"--height-field needs --observers FILE"};
    if (points.empty() && file.empty())
        throw UserError{"no observer: give --observer LAT,LON or --observers FILE"};
    std::vector<Observer> out;
    for (const std::string& text : points) {
        const auto v = parseNumbers(text, "--observer");
        if (v.size() != 2 && v.size() != 3)
            throw UserError{"--observer '" + text + "': expected LAT,LON or LAT,LON,HEIGHT"};
        out.push_back(placeObserver(dataset, terrain, world, v[0], v[1],
                                    v.size() == 3 ? v[2] : heightMeters,
                                    "--observer '" + text + "'"));
    }
    if (!file.empty()) {
        io::PointLayerOptions options;
        options.nameField = nameField;
        options.valueField = heightField;
        auto read = io::readPointLayer(file, options);
        if (!read) throw UserError{read.error()};
        std::size_t index = 0;
        for (const io::NamedPoint& p : read.value()) {
            ++index;
            const std::string what = file + ": point " + std::to_string(index) +
                                     (p.name.empty() ? "" : " ('" + p.name + "')");
            if (!heightField.empty() && !p.value)
                throw UserError{what + ": no value in the height field '" + heightField + "'"};
            Observer o = placeObserver(dataset, terrain, world, p.latDeg, p.lonDeg,
                                       p.value.value_or(heightMeters), what);
            if (!p.name.empty()) o.name = p.name;
            out.push_back(o);
        }
    }
    return out;
}

}  // namespace terracast::app
