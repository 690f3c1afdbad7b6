#include <terracast/core/HeightField.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <terracast/core/Check.h>
#include <terracast/core/LargeBuffer.h>

namespace terracast {

std::optional<double> surfaceHeight(const HeightField& hf, double gx, double gy) {
    constexpr double kBorderSlack = 1e-6;  // cells
    if (hf.width() < 2 || hf.height() < 2) return std::nullopt;
    if (!(gx >= -kBorderSlack && gy >= -kBorderSlack && gx <= hf.cellsX() + kBorderSlack &&
          gy <= hf.cellsY() + kBorderSlack))
        return std::nullopt;
    gx = std::clamp(gx, 0.0, double(hf.cellsX()));
    gy = std::clamp(gy, 0.0, double(hf.cellsY()));
    const int i0 = std::min(int(gx), hf.cellsX() - 1);
    const int j0 = std::min(int(gy), hf.cellsY() - 1);
    // A point on a cell edge belongs to every cell there (DESIGN.md): the first
    // of them that is not a hole gives the height (they agree on the edge).
    const int is[2] = {i0, gx == double(i0) ? i0 - 1 : i0};
    const int js[2] = {j0, gy == double(j0) ? j0 - 1 : j0};
    for (const int i : is)
        for (const int j : js) {
            if (i < 0 || j < 0) continue;
            if (std::isnan(hf.at(i, j)) || std::isnan(hf.at(i + 1, j)) ||
                std::isnan(hf.at(i, j + 1)) || std::isnan(hf.at(i + 1, j + 1)))
                continue;
            const double u = gx - i, v = gy - j;
            return trianglePlane(hf, i, j, u >= v ? 0 : 1).heightAt(u, v);
        }
    return std::nullopt;
}

HeightGrid::HeightGrid(int width, int height)
    : _width(width),
      _height(height),
      _samples(largeBuffer(HeightField::tiledSampleCount(width, height),
                           std::numeric_limits<float>::quiet_NaN())) {
    TERRACAST_CHECK_GE(width, 0);
    TERRACAST_CHECK_GE(height, 0);
}

HeightGrid HeightGrid::fromRows(int width, int height, std::span<const float> rowMajor) {
    TERRACAST_CHECK_EQ(rowMajor.size(), std::size_t(width) * std::size_t(height));
    HeightGrid grid(width, height);
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i)
            grid.set(i, j, rowMajor[std::size_t(j) * std::size_t(width) + std::size_t(i)]);
    return grid;
}

}  // namespace terracast
