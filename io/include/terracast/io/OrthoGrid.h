#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Result.h>
#include <terracast/io/Dataset.h>

class OGRCoordinateTransformation;

namespace terracast::io {

/// What the user asks of an ortho map's grid (all optional).
struct OrthoGridRequest {
    std::optional<double> crsUnitsPerPixel;       ///< --resolution: output CRS units per pixel
    std::optional<std::array<double, 4>> extent;  ///< xmin, ymin, xmax, ymax (output CRS)
    std::string targetCrs;  ///< anything OGR's SetFromUserInput takes ("EPSG:3857", WKT, PROJ)
};

/// A north-up output grid: pixel (c, r) covers [c, c+1] × [r, r+1] through `geoTransform`.
struct OrthoGrid {
    int width = 0;
    int height = 0;
    std::array<double, 6> geoTransform{0, 1, 0, 0, 0, -1};
    std::string crsWkt;
    bool demGrid = false;  ///< the DEM's own grid: pixel (i, j) is sample (i, j)
};

/// The grid for `request` over `dem`: by default the DEM's own (same geotransform,
/// CRS and size); --t_srs, --extent and --resolution change it. Errors: a CRS OGR
/// cannot read, an empty or non-finite extent, a non-positive resolution, a grid
/// over 65536 pixels a side, a DEM without CRS asked for another CRS.
Result<OrthoGrid> orthoGridFor(const Dataset& dem, const OrthoGridRequest& request);

/// Maps output pixel centres to DEM grid positions (sample (i, j) at (i, j)).
/// Not thread-safe (one OGR transformation); call it from one thread.
class OrthoMapper {
  public:
    static Result<OrthoMapper> create(const Dataset& dem, const OrthoGrid& grid);
    OrthoMapper(OrthoMapper&&) noexcept;
    OrthoMapper& operator=(OrthoMapper&&) noexcept;
    ~OrthoMapper();

    /// DEM grid positions of the centres of row `row`'s pixels (NaN where PROJ
    /// cannot transform), `grid.width` of them.
    void demGridOfRow(int row, std::vector<glm::dvec2>& out) const;

  private:
    OrthoMapper() = default;
    OrthoGrid _grid;
    std::array<double, 6> _demInverse{};
    std::unique_ptr<OGRCoordinateTransformation> _toDem;  ///< null: same CRS
};

}  // namespace terracast::io
