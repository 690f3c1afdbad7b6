#pragma once
// --fill-voids: GDAL's FillNodata (the gdal_fillnodata algorithm: inverse
// distance weighting from the valid samples around each void, searching up to a
// distance) applied to a dataset's samples as the cache is built.

#include <cstdint>
#include <string>

#include <terracast/core/Result.h>

namespace terracast::io::detail {

struct FillStats {
    std::uint64_t filled = 0;     ///< voids samples that got a height
    std::uint64_t remaining = 0;  ///< void samples farther than the search distance
    std::uint64_t valid = 0;      ///< valid samples after filling
    double min = 0, max = 0;      ///< height range after filling
};

/// Fills the voids (NaN) of `tiled` (HeightField's layout, width × height samples)
/// in place, each from valid samples within `maxSearchCells`. Needs a row-major
/// copy of the samples (4 bytes each) while it works. `name` names the dataset in
/// errors.
Result<FillStats> fillVoids(float* tiled, int width, int height, double maxSearchCells,
                            bool showProgress, const std::string& name);

}  // namespace terracast::io::detail
