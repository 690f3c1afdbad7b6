#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include <terracast/core/HeightField.h>

namespace terracast {

/// The height range of a box of the pyramid, in the DEM's height unit (before
/// vertical exaggeration). A box over nothing but holes is empty: min = +inf,
/// max = -inf, so `min <= max` is false and every "ray above max" test passes.
struct MinMax {
    float min;
    float max;
    bool empty() const { return !(min <= max); }
};

/// Shape of a min/max pyramid over a height field's cells.
///
/// Level 0 has one box per tile of T × T cells (T = 2^tileLog2); box (x, y) covers
/// cells [x·T, x·T + T) × [y·T, y·T + T) and bounds every valid sample those cells
/// touch, border samples included. Level k+1 merges 2 × 2 boxes of level k; the
/// last level is a single box over the whole grid.
struct PyramidLayout {
    struct Level {
        int nodesX;
        int nodesY;
        std::size_t offset;  ///< index of node (0, 0) in the flat node array
    };

    int tileLog2 = 0;
    std::vector<Level> levels;
    std::size_t nodeCount = 0;

    /// @attention width, height >= 2 samples; 0 <= tileLog2 <= 12.
    static PyramidLayout make(int width, int height, int tileLog2);
    int levelCount() const { return int(levels.size()); }
    int topLevel() const { return levelCount() - 1; }
    /// Cells along one side of a box at `level`, as a power of two.
    int cellLog2(int level) const { return tileLog2 + level; }
};

/// Read-only view of a min/max pyramid (nodes in memory-mapped cache or a vector).
class MinMaxPyramid {
  public:
    MinMaxPyramid() = default;
    /// @attention `nodes` must hold layout.nodeCount entries.
    MinMaxPyramid(PyramidLayout layout, const MinMax* nodes)
        : _layout(std::move(layout)), _nodes(nodes) {}

    const PyramidLayout& layout() const { return _layout; }
    int levelCount() const { return _layout.levelCount(); }
    int topLevel() const { return _layout.topLevel(); }
    int tileLog2() const { return _layout.tileLog2; }
    int nodesX(int level) const { return _layout.levels[std::size_t(level)].nodesX; }
    int nodesY(int level) const { return _layout.levels[std::size_t(level)].nodesY; }
    const MinMax& node(int level, int x, int y) const {
        const auto& l = _layout.levels[std::size_t(level)];
        return _nodes[l.offset + std::size_t(y) * std::size_t(l.nodesX) + std::size_t(x)];
    }
    /// Height range of the whole grid (empty if the grid has no valid sample).
    const MinMax& root() const { return node(topLevel(), 0, 0); }
    const MinMax* data() const { return _nodes; }

  private:
    PyramidLayout _layout;
    const MinMax* _nodes = nullptr;
};

/// The height range of samples [i0, i1] × [j0, j1] (inclusive), nodata skipped;
/// empty when none is valid. Level 0 boxes are this over their cells' samples.
/// @attention 0 <= i0, i1 < width, 0 <= j0, j1 < height.
MinMax sampleRange(const HeightField& heights, int i0, int j0, int i1, int j1);

/// Builds every level of the pyramid in one pass over the samples (level 0 from the
/// samples in parallel, the coarser levels from it). Returns the flat node array in
/// PyramidLayout order.
std::vector<MinMax> buildPyramidNodes(const HeightField& heights, const PyramidLayout& layout);

/// A pyramid that owns its nodes (tests, --no-cache).
class OwnedPyramid {
  public:
    OwnedPyramid(const HeightField& heights, int tileLog2)
        : _layout(PyramidLayout::make(heights.width(), heights.height(), tileLog2)),
          _nodes(buildPyramidNodes(heights, _layout)) {}
    MinMaxPyramid view() const { return MinMaxPyramid(_layout, _nodes.data()); }

  private:
    PyramidLayout _layout;
    std::vector<MinMax> _nodes;
};

/// Default tile size of pyramid level 0 (cells per side, log2). See BENCHMARKS.md.
inline constexpr int kDefaultPyramidTileLog2 = 4;

}  // namespace terracast
