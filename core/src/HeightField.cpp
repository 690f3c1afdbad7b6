#include <terracast/core/HeightField.h>

#include <limits>

#include <terracast/core/Check.h>

namespace terracast {

HeightGrid::HeightGrid(int width, int height)
    : _width(width),
      _height(height),
      _samples(HeightField::tiledSampleCount(width, height),
               std::numeric_limits<float>::quiet_NaN()) {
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
