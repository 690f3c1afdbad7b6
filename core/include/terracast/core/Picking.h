#pragma once

#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast {

/// Where a pixel's ray meets the terrain, in every frame a user asks for.
///
/// One function (surfacePoint) computes it for `terracast pick`, the georeferenced
/// raster (`render --georef`) and the viewer readout, so they agree by construction.
struct SurfacePoint {
    glm::dvec2 grid{0.0};  ///< grid space: fractional column i, row j (sample (i, j) at i, j)
    /// The real position, heights not exaggerated: flat Earth, map metres with z =
    /// elevation; round Earth, ECEF metres on WGS84.
    glm::dvec3 world{0.0};
    /// The position in the view's world frame (heights exaggerated): what the camera
    /// sees there (imagePointFromWorld, the viewer's pivots).
    glm::dvec3 view{0.0};
    glm::dvec2 crs{0.0};  ///< the DEM's CRS coordinates (x = easting or longitude)
    double lonDeg = 0;    ///< WGS84 (EPSG:4326)
    double latDeg = 0;    ///< WGS84 (EPSG:4326)
    /// Height of the terrain surface (DESIGN.md's triangles) at the point, in the
    /// DEM's unit, not exaggerated.
    double elevation = 0;
    /// Straight-line distance from the camera to the point, metres, with heights
    /// not exaggerated (the real distance; with exaggeration 1 it is the distance
    /// along the ray, `render --depth`'s value up to float rounding; with refraction
    /// the chord of the bent ray).
    double distanceMeters = 0;
    int cellI = -1, cellJ = -1, triangle = -1;  ///< the hit triangle
};

/// The surface point of `hit`, the first hit of `camera`'s ray through image-plane
/// point (px, py) (pixels from the top-left corner; pixel (x, y)'s centre is
/// (x + ½, y + ½)). nullopt for sky (an invalid hit). On the round Earth `hitRay`
/// is the hit's segment (HitBuffer::hitRays, PathHit) and is required.
///
/// The point is the intersection, in double precision, of the ray (flat Earth: the
/// double-precision camera ray; round Earth: the hit's grid-space segment) with
/// the plane of the hit triangle: it depends on the hit's cell, triangle and
/// segment, not on its float distance, so every traversal mode gives the same point.
/// Longitude, latitude and CRS coordinates come from the grid position through the
/// DEM's exact maps (GDAL/PROJ), in both Earth models.
std::optional<SurfacePoint> surfacePoint(const Terrain& terrain, const World& world,
                                         const Camera& camera, double px, double py, const Hit& hit,
                                         const HitRay* hitRay = nullptr);

/// Casts the ray through image-plane point (px, py) (see surfacePoint) from the
/// camera with `traversal` and returns its surface point, nullopt for sky. For
/// (x + ½, y + ½) the ray is bit for bit the one castFrame casts for pixel (x, y).
std::optional<SurfacePoint> pickImagePoint(const Terrain& terrain, const World& world,
                                           const Camera& camera, double px, double py,
                                           Traversal traversal = Traversal::Pyramid);

/// The image-plane position (pixels from the top-left corner, see surfacePoint) at
/// which `camera` sees world point `world` (the view's frame, heights exaggerated);
/// nullopt when the point is not in front of the camera.
std::optional<glm::dvec2> imagePointFromWorld(const Camera& camera, glm::dvec3 world);

/// Per-pixel surface points of a cast frame as planes of doubles (row-major, row 0
/// at the top), NaN for sky: what `render --georef` writes.
struct GeorefBands {
    int width = 0;
    int height = 0;
    std::vector<double> lonDeg, latDeg, elevation, distanceMeters;
};

/// surfacePoint for every pixel centre of `hits` (cast from `camera`), over all cores.
GeorefBands georefBands(const Terrain& terrain, const World& world, const Camera& camera,
                        const HitBuffer& hits);

}  // namespace terracast
