#include <terracast/core/Voids.h>

#include <algorithm>
#include <cmath>
#include <deque>

namespace terracast {

VoidSummary summarizeVoids(const HeightField& heights, int keepLargest) {
    const int w = heights.width(), h = heights.height();
    const auto index = [w](int i, int j) { return std::size_t(j) * std::size_t(w) + std::size_t(i); };
    std::vector<bool> seen(std::size_t(w) * std::size_t(h), false);
    VoidSummary summary;
    std::deque<std::pair<int, int>> queue;
    for (int j0 = 0; j0 < h; ++j0)
        for (int i0 = 0; i0 < w; ++i0) {
            if (seen[index(i0, j0)] || !std::isnan(heights.at(i0, j0))) continue;
            VoidRegion region{0, i0, j0, i0, j0, false};
            seen[index(i0, j0)] = true;
            queue.emplace_back(i0, j0);
            while (!queue.empty()) {
                const auto [i, j] = queue.front();
                queue.pop_front();
                ++region.samples;
                region.minI = std::min(region.minI, i);
                region.maxI = std::max(region.maxI, i);
                region.minJ = std::min(region.minJ, j);
                region.maxJ = std::max(region.maxJ, j);
                if (i == 0 || j == 0 || i == w - 1 || j == h - 1) region.touchesBorder = true;
                const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
                for (int k = 0; k < 4; ++k) {
                    const int ni = i + di[k], nj = j + dj[k];
                    if (ni < 0 || nj < 0 || ni >= w || nj >= h || seen[index(ni, nj)]) continue;
                    if (!std::isnan(heights.at(ni, nj))) continue;
                    seen[index(ni, nj)] = true;
                    queue.emplace_back(ni, nj);
                }
            }
            summary.holeSamples += region.samples;
            ++summary.regions;
            if (!region.touchesBorder) ++summary.interiorRegions;
            summary.largest.push_back(region);
            std::stable_sort(summary.largest.begin(), summary.largest.end(),
                             [](const VoidRegion& a, const VoidRegion& b) {
                                 return a.samples > b.samples;
                             });
            if (int(summary.largest.size()) > keepLargest) summary.largest.pop_back();
        }
    return summary;
}

}  // namespace terracast
