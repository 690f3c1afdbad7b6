#pragma once

#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/GeoReference.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/Renderer.h>
#include <terracast/core/Terrain.h>

namespace terracast {

/// Where a pixel's ray meets the terrain, in every frame a user asks for.
///
/// One function (surfacePoint) computes it for `terracast pick`, the georeferenced
/// raster (`render --georef`) and the viewer readout, so they agree by construction.
struct SurfacePoint {
    glm::dvec2 grid{0.0};   ///< grid space: fractional column i, row j (sample (i, j) at i, j)
    glm::dvec3 world{0.0};  ///< world metres; z = elevation (not exaggerated)
    glm::dvec2 crs{0.0};    ///< the DEM's CRS coordinates (x = easting or longitude)
    double lonDeg = 0;      ///< WGS84 (EPSG:4326)
    double latDeg = 0;      ///< WGS84 (EPSG:4326)
    /// Height of the terrain surface (DESIGN.md's triangles) at the point, in the
    /// DEM's unit, not exaggerated.
    double elevation = 0;
    /// Straight-line distance from the camera to the point in the world frame, in
    /// metres, with heights not exaggerated (the real distance; with exaggeration 1
    /// it is the ray distance, `render --depth`'s value up to float rounding).
    double distanceMeters = 0;
    int cellI = -1, cellJ = -1, triangle = -1;  ///< the hit triangle
};

/// The surface point of `hit`, the first hit of `camera`'s ray through image-plane
/// point (px, py) (pixels from the top-left corner; pixel (x, y)'s centre is
/// (x + ½, y + ½)). nullopt for sky (an invalid hit).
///
/// The point is the intersection, in double precision, of the double-precision ray
/// with the plane of the hit triangle: it depends on the hit's cell and triangle,
/// not on its float distance, so every traversal mode gives the same point.
std::optional<SurfacePoint> surfacePoint(const Terrain& terrain, const GeoReference& geo,
                                         const Camera& camera, double px, double py,
                                         const Hit& hit);

/// Casts the ray through image-plane point (px, py) (see surfacePoint) from the
/// camera with `traversal` and returns its surface point, nullopt for sky. For
/// (x + ½, y + ½) the ray is bit for bit the one castFrame casts for pixel (x, y).
std::optional<SurfacePoint> pickImagePoint(const Terrain& terrain, const GeoReference& geo,
                                           const Camera& camera, double px, double py,
                                           Traversal traversal = Traversal::Pyramid);

/// The image-plane position (pixels from the top-left corner, see surfacePoint) at
/// which `camera` sees world point `world` (z exaggerated like the camera's frame);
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
GeorefBands georefBands(const Terrain& terrain, const GeoReference& geo, const Camera& camera,
                        const HitBuffer& hits);

}  // namespace terracast
