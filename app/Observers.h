#pragma once
// Observers on a DEM, from the command line (--observer LAT,LON[,H]) or a point file
// (--observers FILE): `viewshed`, and render's --viewshed-from.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>

#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>
#include <terracast/io/Dataset.h>

namespace terracast::app {

/// One observer, placed on the grid.
struct Observer {
    glm::dvec2 grid{0.0};       ///< fractional (i, j) where it stands
    double heightMeters = 1.7;  ///< its eye above the ground
    double lonDeg = 0, latDeg = 0;
    std::string name;  ///< from the point file's name field, or "LAT,LON"
};

/// The observer at (lat, lon), its eye `heightMeters` above the ground, or UserError
/// naming `what` when the place is off the DEM or over a hole, or the height is bad.
Observer placeObserver(const io::Dataset& dataset, const Terrain& terrain, const World& world,
                       double latDeg, double lonDeg, double heightMeters, const std::string& what);

/// --observer (repeatable) / --observers FILE / --height-field / --name-field /
/// --observer-height.
struct ObserverOptions {
    std::vector<std::string> points;  ///< LAT,LON[,HEIGHT]
    std::string file;
    std::string heightField;
    std::string nameField;
    double heightMeters = 1.7;

    void add(CLI::App& cmd);
    /// Every observer, validated (throws UserError naming the option or file): at
    /// least one, each on the DEM, on data, at a height of 0 or more.
    std::vector<Observer> resolve(const io::Dataset& dataset, const Terrain& terrain,
                                  const World& world) const;
};

}  // namespace terracast::app
