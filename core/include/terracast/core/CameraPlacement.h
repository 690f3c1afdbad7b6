#pragma once
// Where a view's camera goes (DESIGN.md: the camera is geodetic): a pose or an orbit
// viewpoint as given, or the default view of the whole dataset; an orbit range that
// fits the dataset in the image; and the checks that keep a camera in a sensible
// place: finite numbers, angles in range, near the data, above the terrain.

#include <optional>
#include <string>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/GridFrame.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast {

/// Where a camera is, before it meets a dataset: a geodetic pose, an orbit
/// viewpoint, or neither (the default view of the whole dataset).
struct CameraSpec {
    std::optional<GeodeticPose> pose;
    /// rangeMeters <= 0: the range that fits the dataset; latDeg NaN: the focus is
    /// the dataset's centre.
    std::optional<OrbitPose> orbit;
    double fovDeg = 45;
};

/// The world bounds of a grid's samples: the world x, y of the grid's centre and
/// the distance (world metres, horizontal) from it to the farthest corner sample.
struct Footprint {
    glm::dvec2 centre{0.0};
    double radiusMeters = 0;
};

/// The footprint of a grid of `width` × `height` samples in the map frame `frame`
/// (independent of the frame's exaggeration).
Footprint gridFootprint(int width, int height, const GridFrame& frame);

/// What camera placement needs of a dataset: its terrain and the world frame of a
/// view (io::Dataset::terrain and ::world), and the range of its valid heights (the
/// DEM unit, not exaggerated). A view: both references outlive it.
struct PlacementSite {
    const Terrain& terrain;
    const World& world;
    double minHeight = 0;
    double maxHeight = 0;
};

/// The smallest orbit range (exaggerated world metres) at which every pyramid box
/// that holds data (a coarse level, about 16 to 32 boxes a side, each at its own
/// height range) is in the image with a 5 % margin, for `orbit`'s focus, heading and
/// pitch (its rangeMeters is ignored) and the focus at `focusHeightMeters`; on the
/// round Earth each box is sampled at 3 × 3 points to bound the curved surface. When
/// even 1000 footprint radii do not fit (a view from below), 1.5 radii over tan(fov / 2).
double fittingRange(const PlacementSite& site, OrbitPose orbit, double focusHeightMeters,
                    double fovDeg, int width, int height);

/// `orbit` with its focus slid along its heading (within ±`radiusMeters` of where
/// it is, at `focusHeightMeters`) to where fittingRange is smallest, and that range:
/// the default view centres the data in the image rather than the grid's centre.
OrbitPose slideToFit(const PlacementSite& site, OrbitPose orbit, double focusHeightMeters,
                     double fovDeg, int width, int height, double radiusMeters);

/// The geodetic pose of the camera `spec` describes over `site`, validated: finite
/// numbers; field of view in 0.1..170°, exaggeration in (0, 1000], pitch in
/// -90..90, roll in -180..180; latitude and longitude in range on a geographic
/// dataset; |height| < 10⁸ m; within 100 footprint radii (+ 100 km) of the data;
/// above the terrain. An orbit without a focus looks at the dataset's centre at its
/// middle height, slid along the heading to fit best (slideToFit); an orbit without
/// a range is at fittingRange. The default view of a dataset spanning more than a
/// quarter of the Earth is the globe from straight above, its disc filling 90 % of
/// the image's shorter side; a flat-Earth default that would sit past a pole looks
/// straight down; any pose past a pole is refused. Fails with one line
/// that says what is wrong ("camera pitch -95.000000 must be in -90..90").
/// A focus over a hole of the DEM (an orbit's look-at without a height) is at the
/// height of the nearest valid surface, and `note` (when given) says so.
Result<GeodeticPose> placeCamera(const PlacementSite& site, const CameraSpec& spec, int width,
                                 int height, std::string* note = nullptr);

}  // namespace terracast
