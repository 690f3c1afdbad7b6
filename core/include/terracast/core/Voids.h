#pragma once
// Where a height field's voids are: its holes (NaN samples) as connected regions
// (4-neighbours), for `info` and for a user deciding on --fill-voids.

#include <cstdint>
#include <vector>

#include <terracast/core/HeightField.h>

namespace terracast {

/// One connected region of nodata samples.
struct VoidRegion {
    std::uint64_t samples = 0;
    int minI = 0, minJ = 0, maxI = 0, maxJ = 0;  ///< bounding box, samples (inclusive)
    /// It reaches the grid's border: most often the edge of the coverage (a missing
    /// mosaic tile, a margin, the sea), not a void inside the data.
    bool touchesBorder = false;
};

struct VoidSummary {
    std::uint64_t holeSamples = 0;
    std::uint64_t regions = 0;          ///< connected regions in all
    std::uint64_t interiorRegions = 0;  ///< of them, those not touching the border
    std::vector<VoidRegion> largest;    ///< the largest, biggest first
};

/// The voids of `heights`, keeping the `keepLargest` largest regions. One pass
/// with a bit per sample and a queue of at most one region's border.
VoidSummary summarizeVoids(const HeightField& heights, int keepLargest);

}  // namespace terracast
