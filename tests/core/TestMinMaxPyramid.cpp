#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/core/MinMaxPyramid.h>

#include "TerrainFixtures.h"

using namespace terracast;

TEST_CASE("MinMaxPyramid: boxes bound every sample their cells touch", "[pyramid]") {
    for (int tileLog2 : {0, 1, 2, 4}) {
        for (unsigned seed : {1u, 2u, 3u}) {
            const int w = 17 + int(seed) * 11, h = 9 + int(seed) * 13;
            const auto owned = test::makeRandomTerrain(w, h, seed, 0.2, tileLog2);
            const MinMaxPyramid pyr = owned.pyramid.view();
            const HeightField hf = owned.grid.view();
            INFO("tileLog2 " << tileLog2 << " seed " << seed);
            for (int level = 0; level < pyr.levelCount(); ++level) {
                const int side = 1 << pyr.layout().cellLog2(level);
                for (int y = 0; y < pyr.nodesY(level); ++y)
                    for (int x = 0; x < pyr.nodesX(level); ++x) {
                        const MinMax box = pyr.node(level, x, y);
                        float lo = INFINITY, hi = -INFINITY;
                        for (int j = y * side; j <= std::min((y + 1) * side, hf.height() - 1); ++j)
                            for (int i = x * side; i <= std::min((x + 1) * side, hf.width() - 1);
                                 ++i) {
                                const float s = hf.at(i, j);
                                if (std::isnan(s)) continue;
                                lo = std::min(lo, s);
                                hi = std::max(hi, s);
                            }
                        // Tight and conservative: exactly the range of the samples.
                        REQUIRE(box.min == lo);
                        REQUIRE(box.max == hi);
                    }
            }
            REQUIRE(pyr.nodesX(pyr.topLevel()) == 1);
            REQUIRE(pyr.nodesY(pyr.topLevel()) == 1);
        }
    }
}

TEST_CASE("MinMaxPyramid: an all-nodata tile has no box", "[pyramid]") {
    HeightGrid grid(9, 9);
    for (int j = 0; j < 9; ++j)
        for (int i = 5; i < 9; ++i) grid.set(i, j, float(i + j));
    const OwnedPyramid owned(grid.view(), 2);  // tiles of 4x4 cells: 2x2 tiles
    const MinMaxPyramid pyr = owned.view();
    REQUIRE(pyr.nodesX(0) == 2);
    REQUIRE(pyr.node(0, 0, 0).empty());  // cells 0..3 touch samples 0..4: all nodata
    REQUIRE(pyr.node(0, 0, 1).empty());
    REQUIRE_FALSE(pyr.node(0, 1, 0).empty());
    REQUIRE(pyr.node(0, 1, 0).min == 5.0f);
    REQUIRE(pyr.root().max == 16.0f);
}

TEST_CASE("MinMaxPyramid: layout of odd sizes", "[pyramid]") {
    const PyramidLayout l = PyramidLayout::make(1201, 1201, 4);  // 1200 cells, 75 tiles
    REQUIRE(l.levels[0].nodesX == 75);
    REQUIRE(l.levels[1].nodesX == 38);
    REQUIRE(l.levels.back().nodesX == 1);
    std::size_t total = 0;
    for (const auto& level : l.levels)
        total += std::size_t(level.nodesX) * std::size_t(level.nodesY);
    REQUIRE(total == l.nodeCount);
}
