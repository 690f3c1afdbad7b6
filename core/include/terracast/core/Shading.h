#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/ImageryLayer.h>
#include <terracast/core/Terrain.h>

namespace terracast {

/// A colour ramp over elevation, as in gdaldem color-relief: entries sorted by
/// height, colours linearly interpolated, clamped at the ends.
class ColorRamp {
  public:
    struct Entry {
        double height;   ///< DEM unit; for percent entries resolved against the range
        glm::vec4 rgba;  ///< 0..1
    };
    /// The built-in hypsometric tint, stretched over [minHeight, maxHeight].
    static ColorRamp hypsometric(double minHeight, double maxHeight);
    /// Parses gdaldem color-relief text ("elevation R G B [A]" per line, "nv" for
    /// nodata, "N%" for percent of [minHeight, maxHeight], '#' comments, names
    /// white/black/red/green/blue/yellow/cyan/magenta/gray). On error returns
    /// nullopt and sets `error` to a message naming the line.
    static std::optional<ColorRamp> parse(std::string_view text, double minHeight, double maxHeight,
                                          std::string& error);

    glm::vec3 colorAt(double height) const;
    const std::vector<Entry>& entries() const { return _entries; }
    /// The file's "nv" colour, the void colour of holes (VoidFloor.h), if it gave one.
    const std::optional<glm::vec3>& nodataColor() const { return _nodata; }

  private:
    std::vector<Entry> _entries;
    std::optional<glm::vec3> _nodata;
};

/// How hits become colours.
struct ShadingOptions {
    std::optional<ColorRamp> ramp;  ///< default: hypsometric over the DEM's range
    double sunAzimuthDeg = 315;     ///< clockwise from north, as gdaldem
    double sunAltitudeDeg = 45;
    bool shadows = false;
    /// Aerial perspective: colours fade to the horizon's haze over this distance
    /// (world metres, e-folding); 0 turns it off.
    double hazeMeters = 0;
    /// True north, east and up in the world frame at the camera (World::axesAt),
    /// for the sun and the sky.
    glm::dvec3 north{0.0, 1.0, 0.0};
    glm::dvec3 east{1.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
    /// The camera's height above the terrain's height reference, metres: the sky
    /// darkens to space above the atmosphere (round Earth views from orbit).
    double cameraHeightMeters = 0;
    double minHeight = 0;  ///< also the height of the void floor (VoidFloor.h)
    double maxHeight = 1;
    /// The colour of the void floor seen through holes, unless the ramp has an "nv"
    /// line: a neutral dark grey, unlike sky, snow or any tint.
    glm::vec3 voidColor{0.36f, 0.34f, 0.33f};
    /// Imagery draped over the terrain, later layers on top ("over" with their
    /// alpha); where none covers a hit, the tint shows.
    std::vector<ImageryLayer> imageryLayers;
    /// How much hillshade and shadows darken the imagery, in [0, 1]: 0 keeps the
    /// imagery's own colours (with hazeMeters 0 a hit shows exactly the bilinear
    /// imagery sample), 1 shades it as the tint is shaded.
    double imageryShade = 0.5;
    /// Shading normals. false (the default): the surface's smooth normal, Horn's
    /// gradient of the heights at the samples interpolated bilinearly to the hit and
    /// taken over a stride matching the pixel's footprint far away (shadingNormal);
    /// true (--flat-shading): each hit triangle's own normal, the exact facets. The
    /// hits themselves are the same either way.
    bool flatShading = false;
};

/// The imagery layers composited at a world position (later layers over earlier
/// ones): colour in 0..1 and total alpha; alpha 0 where no layer covers it.
glm::vec4 compositeImagery(const std::vector<ImageryLayer>& layers, glm::dvec2 worldXY);

/// An 8-bit RGB image, row-major, row 0 at the top.
struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;
};

/// Where each pixel's ray comes from, for shading: its grid-space ray (the one the
/// hit was cast along) and its unit world direction (for the sky colour).
struct PixelRays {
    std::function<GridRay(int x, int y)> grid;
    std::function<glm::dvec3(int x, int y)> worldDir;
    /// The angle one pixel subtends, radians: a hit t metres away covers about
    /// t · pixelAngleRad metres of terrain, over which its smooth normal is filtered.
    /// 0: no filtering (the ortho map, one pixel per sample).
    double pixelAngleRad = 0;
    /// World metres to the void floor of a ray that hits no terrain, NaN for sky;
    /// empty: no floor (ortho: holes stay transparent).
    std::function<float(int x, int y)> voidMeters;
};

/// Horn's (1981) gradient of the heights at sample (i, j) over a stride of `stride`
/// samples, (dh/di, dh/dj) in DEM units per cell: the 3 × 3 weighted differences
/// gdaldem hillshade uses. Where one of the nine samples is nodata or outside the
/// grid, centred differences along the row and column, one-sided where only one
/// neighbour exists, 0 along an axis with neither. nullopt where (i, j) itself is
/// outside the grid or nodata.
std::optional<glm::dvec2> hornGradient(const HeightField& heights, int i, int j, int stride);

/// The world normal (unit, pointing up) that shades `hit` at grid point `gridPoint`.
/// `flat`: the hit triangle's own normal. Otherwise the smooth normal: hornGradient
/// at the samples, interpolated bilinearly to the point (continuous across triangle
/// and cell edges; at a sample it is that sample's Horn normal, as gdaldem's), over
/// the sample lattice of stride 2^L where the footprint covers about 2^L cells
/// (L = log2(footprintMeters / cell size), blended between the two nearest levels,
/// clamped to the grid's size), so that a far pixel's shade is its footprint's
/// mean slope rather than one arbitrary triangle of the many it covers.
glm::dvec3 shadingNormal(const Terrain& terrain, const Hit& hit, const glm::dvec3& gridPoint,
                         double footprintMeters, bool flat);

/// Shades cast hits: tint, hillshade, optional cast shadows (secondary rays via
/// the pyramid walk), aerial perspective, sky gradient. Any projection.
RgbImage shadeHits(const Terrain& terrain, const PixelRays& rays, const HitBuffer& hits,
                   const ShadingOptions& options);

/// shadeHits for the primary rays of a perspective camera.
RgbImage shadeFrame(const Terrain& terrain, const Camera& camera, const HitBuffer& hits,
                    const ShadingOptions& options);

/// The frame's colours from `samples` rays per pixel (a square number, 1..64): the
/// mean of shadeHits over castFrameSample's hits for k = 0 .. samples − 1 (the
/// centre rays' `hits` alone when samples is 1). `hits` stays what --depth, --georef
/// and pick report; the sub-pixel rays walk with `traversal` from the camera.
RgbImage shadeFrameSampled(const Terrain& terrain, const Camera& camera, const HitBuffer& hits,
                           const ShadingOptions& options, int samples, Traversal traversal);

}  // namespace terracast
