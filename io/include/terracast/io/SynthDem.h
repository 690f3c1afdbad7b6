#pragma once

#include <cstdint>
#include <filesystem>

#include <terracast/core/Result.h>

namespace terracast::io {

/// A deterministic procedural terrain: ridged multifractal noise (Musgrave) over a
/// domain-warped base of rolling hills and valleys, with octaves down to the cell.
struct SynthOptions {
    int size = 512;  ///< samples per side
    std::uint32_t seed = 1;
    double cellMeters = 30.0;    ///< ground sample distance
    int epsg = 32632;            ///< WGS 84 / UTM zone 32N (the western Alps)
    double originX = 330000.0;   ///< CRS x of the upper-left corner
    double originY = 5100000.0;  ///< CRS y of the upper-left corner
    bool showProgress = true;
};

/// The height in metres of the synthetic terrain at ground position (x, y) metres.
double synthHeight(double xMeters, double yMeters, std::uint32_t seed, double finestMeters);

/// Writes the terrain as a tiled, DEFLATE-compressed Int16 GeoTIFF with real
/// georeference, in bands of rows (never the whole raster in memory), multi-threaded,
/// to a temporary name renamed at the end.
Status writeSynthDem(const std::filesystem::path& path, const SynthOptions& options);

}  // namespace terracast::io
