#pragma once
// Summits of a height field by topographic prominence (issue 14's --peaks): the
// height of a summit above the highest saddle that connects it to higher ground.

#include <cstdint>
#include <vector>

#include <terracast/core/HeightField.h>

namespace terracast {

struct Peak {
    int i = 0, j = 0;               ///< its sample
    double height = 0;              ///< DEM unit
    double prominence = 0;          ///< above its key saddle (DEM unit)
    bool highest = false;           ///< the highest summit of its connected region
};

/// The summits with at least `minProminence` (and more than 0), the most prominent
/// first. Summits are
/// local maxima of the surface (the samples joined by the cells' triangle edges: the
/// four neighbours and the diagonal (i+1, j+1), (i-1, j-1)); plateaus count once.
/// The highest summit of each connected region of data has, as its prominence, its
/// height above the lowest sample of that region. Prominence is measured within the
/// DEM: a summit whose key saddle lies beyond the DEM's edge gets the prominence the
/// DEM shows (at most its true one). O(N log N) time, 12 bytes a sample.
std::vector<Peak> findPeaks(const HeightField& heights, double minProminence);

}  // namespace terracast
