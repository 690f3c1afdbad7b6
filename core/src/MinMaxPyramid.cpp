#include <terracast/core/MinMaxPyramid.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <terracast/core/Check.h>
#include <terracast/core/LargeBuffer.h>

namespace terracast {

namespace {
constexpr MinMax kEmpty{std::numeric_limits<float>::infinity(),
                        -std::numeric_limits<float>::infinity()};

MinMax merge(MinMax a, MinMax b) { return {std::min(a.min, b.min), std::max(a.max, b.max)}; }
}  // namespace

PyramidLayout PyramidLayout::make(int width, int height, int tileLog2) {
    TERRACAST_CHECK_GE(width, 2);
    TERRACAST_CHECK_GE(height, 2);
    TERRACAST_CHECK(tileLog2 >= 0 && tileLog2 <= 12);
    PyramidLayout layout;
    layout.tileLog2 = tileLog2;
    const int tile = 1 << tileLog2;
    int nx = (width - 1 + tile - 1) / tile;
    int ny = (height - 1 + tile - 1) / tile;
    std::size_t offset = 0;
    for (;;) {
        layout.levels.push_back({nx, ny, offset});
        offset += std::size_t(nx) * std::size_t(ny);
        if (nx == 1 && ny == 1) break;
        nx = (nx + 1) / 2;
        ny = (ny + 1) / 2;
    }
    layout.nodeCount = offset;
    return layout;
}

MinMax sampleRange(const HeightField& heights, int i0, int j0, int i1, int j1) {
    // Each row a tile's run at a time (contiguous samples), four lanes at a time
    // where SSE2 is there (every x86-64): min and max return their second operand,
    // the running value, where the sample is NaN, as the comparisons below leave it,
    // so holes are left out.
    MinMax box = kEmpty;
#if defined(__SSE2__)
    __m128 lo = _mm_set1_ps(kEmpty.min), hi = _mm_set1_ps(kEmpty.max);
#endif
    for (int j = j0; j <= j1; ++j) {
        const float* row = heights.data() + heights.rowOffset(j);
        HeightField::forEachTileRun(i0, i1 + 1, [&](int i, int n) {
            const float* run = row + heights.columnOffset(i);
            int k = 0;
#if defined(__SSE2__)
            for (; k + 4 <= n; k += 4) {
                const __m128 h = _mm_loadu_ps(run + k);
                lo = _mm_min_ps(h, lo);
                hi = _mm_max_ps(h, hi);
            }
#endif
            for (; k < n; ++k) {
                const float h = run[k];
                box.min = h < box.min ? h : box.min;
                box.max = h > box.max ? h : box.max;
            }
        });
    }
#if defined(__SSE2__)
    alignas(16) float los[4], his[4];
    _mm_store_ps(los, lo);
    _mm_store_ps(his, hi);
    for (int q = 0; q < 4; ++q) box = merge(box, {los[q], his[q]});
#endif
    return box;
}

std::vector<MinMax> buildPyramidNodes(const HeightField& heights, const PyramidLayout& layout) {
    std::vector<MinMax> nodes = largeBuffer(layout.nodeCount, kEmpty);
    const int tile = 1 << layout.tileLog2;
    const auto& level0 = layout.levels.front();

    // Level 0: each box bounds the samples its cells touch, i.e. samples
    // [x·T, x·T + T] inclusive (the border row/column is shared with the neighbour).
    tbb::parallel_for(0, level0.nodesY, [&](int y) {
        const int j0 = y * tile;
        const int j1 = std::min(j0 + tile, heights.height() - 1);
        for (int x = 0; x < level0.nodesX; ++x) {
            const int i0 = x * tile;
            const int i1 = std::min(i0 + tile, heights.width() - 1);
            nodes[level0.offset + std::size_t(y) * std::size_t(level0.nodesX) + std::size_t(x)] =
                sampleRange(heights, i0, j0, i1, j1);
        }
    });

    for (std::size_t k = 1; k < layout.levels.size(); ++k) {
        const auto& fine = layout.levels[k - 1];
        const auto& coarse = layout.levels[k];
        tbb::parallel_for(0, coarse.nodesY, [&](int y) {
            for (int x = 0; x < coarse.nodesX; ++x) {
                MinMax box = kEmpty;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int fx = 2 * x + dx, fy = 2 * y + dy;
                        if (fx >= fine.nodesX || fy >= fine.nodesY) continue;
                        box = merge(box,
                                    nodes[fine.offset + std::size_t(fy) * std::size_t(fine.nodesX) +
                                          std::size_t(fx)]);
                    }
                nodes[coarse.offset + std::size_t(y) * std::size_t(coarse.nodesX) +
                      std::size_t(x)] = box;
            }
        });
    }
    return nodes;
}

}  // namespace terracast
