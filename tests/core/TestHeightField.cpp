#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/HeightField.h>

using namespace terracast;

TEST_CASE("HeightField: copyRow and HeightGrid::setRow are at and set, across tiles",
          "[heightfield]") {
    // 75 columns: two whole tiles and a padded one; runs starting and ending inside
    // tiles and on their borders.
    const int w = 75, h = 40;
    HeightGrid grid(w, h);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) grid.set(i, j, float(1000 * j + i));
    const HeightField hf = grid.view();
    for (const int j : {0, 31, 32, 39})
        for (const auto& [i0, count] : {std::pair{0, 75}, std::pair{5, 27}, std::pair{31, 2},
                                        std::pair{32, 32}, std::pair{30, 45}, std::pair{74, 1}}) {
            INFO("row " << j << ", samples " << i0 << " + " << count);
            std::vector<float> row(std::size_t(count), NAN);
            hf.copyRow(j, i0, count, row.data());
            for (int k = 0; k < count; ++k) REQUIRE(row[std::size_t(k)] == hf.at(i0 + k, j));

            HeightGrid other(w, h);
            for (float& v : row) v = -v;
            other.setRow(j, i0, row);
            const HeightField back = other.view();
            for (int jj = 0; jj < h; ++jj)
                for (int i = 0; i < w; ++i) {
                    const bool inRun = jj == j && i >= i0 && i < i0 + count;
                    if (inRun)
                        REQUIRE(back.at(i, jj) == -hf.at(i, jj));
                    else
                        REQUIRE(std::isnan(back.at(i, jj)));  // nothing else written
                }
        }
}
