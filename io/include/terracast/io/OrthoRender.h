#pragma once
// The ortho map (terracast ortho): the terrain seen straight down, one ray per output
// pixel centre through the same exact caster as the perspective views, shaded and
// written as an RGBA GeoTIFF in strips of rows.

#include <cstdint>
#include <filesystem>

#include <terracast/core/FrameCast.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/Result.h>
#include <terracast/core/Shading.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/OrthoGrid.h>

namespace terracast::io {

/// What to render: the grid (orthoGridFor), the caster and the shading.
struct OrthoRequest {
    OrthoGrid grid;
    double exaggeration = 1;  ///< vertical exaggeration (it steepens the hillshade)
    Traversal traversal = Traversal::Pyramid;
    /// The tint or ramp, sun, shadows and imagery; renderOrtho sets the rest (no
    /// haze seen from above; north and east at the grid's centre).
    ShadingOptions shading;
    bool showProgress = true;
};

/// What rendering took.
struct OrthoStats {
    CastStats cast;             ///< the strips' traversal counters; castMs summed
    double shadeMs = 0;         ///< shading and RGBA packing
    std::uint64_t covered = 0;  ///< pixels on the terrain (alpha 255)
};

/// Renders `request` over `dataset` to the RGBA GeoTIFF `output` (alpha 0 off the
/// surface: outside the DEM and in its holes; RgbaGeoTiffWriter: all or nothing).
/// Straight down in grid space is along the ellipsoid normal on the round Earth too
/// (a normal keeps its longitude and latitude), so the map frame's terrain casts the
/// same rays; its hillshade is the map's, as gdaldem's. Fails naming the file when
/// it cannot be written, or when a mapped cache changed while it was cast.
Result<OrthoStats> renderOrtho(const Dataset& dataset, const OrthoRequest& request,
                               const std::filesystem::path& output);

}  // namespace terracast::io
