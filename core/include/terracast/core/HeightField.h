#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace terracast {

/// Read-only view of a regular grid of height samples, stored in square tiles of
/// kTileSize × kTileSize samples (row-major tiles, row-major samples in a tile) so
/// that a ray's neighbourhood is a few pages, not a few rows of a huge raster.
///
/// Sample (i, j) is column i, row j of the source raster (row 0 at the top), in the
/// DEM's height unit before vertical exaggeration. NaN marks nodata. The view does
/// not own its memory: it points into a memory-mapped cache or a HeightGrid.
class HeightField {
  public:
    static constexpr int kTileLog2 = 5;
    static constexpr int kTileSize = 1 << kTileLog2;
    static constexpr int kTileMask = kTileSize - 1;

    HeightField() = default;
    /// @attention `tiledSamples` must hold tiledSampleCount(width, height) floats.
    HeightField(int width, int height, const float* tiledSamples)
        : _width(width), _height(height), _tilesX(tilesAcross(width)), _samples(tiledSamples) {}

    int width() const { return _width; }
    int height() const { return _height; }
    /// Cells are the squares between samples: (width-1) × (height-1).
    int cellsX() const { return _width - 1; }
    int cellsY() const { return _height - 1; }

    /// Sample (i, j); NaN for nodata. @attention 0 <= i < width, 0 <= j < height.
    float at(int i, int j) const { return _samples[columnOffset(i) + rowOffset(j)]; }
    /// The tiled index splits into a part of the column and a part of the row:
    /// at(i, j) = data()[columnOffset(i) + rowOffset(j)]. A walk that steps along
    /// one axis recomputes only that axis's part.
    std::size_t columnOffset(int i) const {
        return (std::size_t(i >> kTileLog2) << (2 * kTileLog2)) + std::size_t(i & kTileMask);
    }
    std::size_t rowOffset(int j) const {
        return ((std::size_t(j >> kTileLog2) * std::size_t(_tilesX)) << (2 * kTileLog2)) +
               (std::size_t(j & kTileMask) << kTileLog2);
    }
    const float* data() const { return _samples; }
    /// Columns [i0, end) of a row cut where tiles meet: run(i, n) for each run of n
    /// columns from i, contiguous in the tiled layout.
    template <class Run>
    static void forEachTileRun(int i0, int end, Run&& run) {
        for (int i = i0; i < end;) {
            const int stop = std::min(end, (i | kTileMask) + 1);
            run(i, stop - i);
            i = stop;
        }
    }
    /// Samples i0 … i0 + count − 1 of row j into `out`, a tile's run at a time.
    /// @attention the samples lie in the grid.
    void copyRow(int j, int i0, int count, float* out) const {
        const float* row = _samples + rowOffset(j);
        forEachTileRun(i0, i0 + count, [&](int i, int n) {
            std::copy_n(row + columnOffset(i), n, out + (i - i0));
        });
    }

    static int tilesAcross(int samples) { return (samples + kTileMask) >> kTileLog2; }
    /// Number of floats in the tiled layout (edge tiles are padded with NaN).
    static std::size_t tiledSampleCount(int width, int height) {
        return std::size_t(tilesAcross(width)) * std::size_t(tilesAcross(height)) * kTileSize *
               kTileSize;
    }
    static std::size_t tiledIndex(int i, int j, int tilesX) {
        const std::size_t tile =
            std::size_t(j >> kTileLog2) * std::size_t(tilesX) + std::size_t(i >> kTileLog2);
        return (tile << (2 * kTileLog2)) + std::size_t((j & kTileMask) << kTileLog2) +
               std::size_t(i & kTileMask);
    }

  private:
    int _width = 0;
    int _height = 0;
    int _tilesX = 0;
    const float* _samples = nullptr;
};

/// One triangle of cell (i, j) of DESIGN.md's surface: the cell is split along the
/// diagonal from sample (i, j) to (i + 1, j + 1); triangle 0 holds u >= v, triangle
/// 1 u < v, with (u, v) the position in the cell. Its height is h00 + a·u + b·v, in
/// the DEM unit, not exaggerated.
struct TrianglePlane {
    double h00, a, b;
    double heightAt(double u, double v) const { return h00 + a * u + b * v; }
};
/// The plane of `triangle` (0 or 1) of a cell whose samples are h00 at (i, j), h10
/// at (i + 1, j), h01 at (i, j + 1) and h11 at (i + 1, j + 1).
inline TrianglePlane trianglePlane(double h00, double h10, double h01, double h11, int triangle) {
    if (triangle == 0) return {h00, h10 - h00, h11 - h10};
    return {h00, h11 - h01, h01 - h00};
}
/// @attention 0 <= i < cellsX(), 0 <= j < cellsY(), triangle 0 or 1.
inline TrianglePlane trianglePlane(const HeightField& hf, int i, int j, int triangle) {
    return trianglePlane(hf.at(i, j), hf.at(i + 1, j), hf.at(i, j + 1), hf.at(i + 1, j + 1),
                         triangle);
}

/// Height of the terrain surface (DESIGN.md: two triangles per cell along the diagonal
/// from sample (i, j) to (i + 1, j + 1)) at grid position `grid` (sample (i, j) at
/// (i, j)), in the DEM unit, not exaggerated. nullopt outside the grid (beyond a
/// 1e-6-cell slack for coordinate round trips, which is clamped onto the border),
/// in a hole, or for a non-finite position. A point on a cell edge takes its height
/// from any cell there that is not a hole, so heights reach up to a hole's border.
std::optional<double> surfaceHeight(const HeightField& heights, double gridX, double gridY);

/// A height field that owns its samples in memory (tests, --no-cache).
class HeightGrid {
  public:
    HeightGrid() = default;
    /// All samples start as nodata (NaN).
    HeightGrid(int width, int height);
    /// From row-major samples (row 0 first), e.g. as read from a raster.
    static HeightGrid fromRows(int width, int height, std::span<const float> rowMajor);

    void set(int i, int j, float h) {
        _samples[HeightField::tiledIndex(i, j, HeightField::tilesAcross(_width))] = h;
    }
    /// Samples i0 … i0 + rowSamples.size() − 1 of row j, a tile's run at a time.
    void setRow(int j, int i0, std::span<const float> rowSamples) {
        const int tilesX = HeightField::tilesAcross(_width);
        HeightField::forEachTileRun(i0, i0 + int(rowSamples.size()), [&](int i, int n) {
            std::copy_n(rowSamples.begin() + (i - i0), n,
                        _samples.begin() + std::ptrdiff_t(HeightField::tiledIndex(i, j, tilesX)));
        });
    }
    HeightField view() const { return HeightField(_width, _height, _samples.data()); }
    int width() const { return _width; }
    int height() const { return _height; }
    std::span<const float> tiledSamples() const { return _samples; }

  private:
    int _width = 0;
    int _height = 0;
    std::vector<float> _samples;
};

}  // namespace terracast
