// The round Earth viewshed's filter (core/src/CurvedEarthFilter.h, internal to core):
// its bounds per block of targets hold every target's own.
#include <cmath>
#include <cstdio>

#include <catch2/catch.hpp>

#include <terracast/core/Visibility.h>

#include "CurvedEarthFilter.h"
#include "TerrainFixtures.h"

using namespace terracast;
using namespace terracast::test;
using detail::CurvedEarthFilter;

namespace {

/// Whether `block` bounds the line of target (i, j) at height z as its own bound
/// would: an envelope and sag no smaller, the lowered walk's end no earlier and the
/// raised one's no later (the exact walk's end lies between them).
bool holds(const CurvedEarthFilter::Bound& block, const CurvedEarthFilter::Bound& own) {
    return block.e >= own.e && block.sag >= own.sag && block.tEndLow >= own.tEndLow &&
           block.tEndHigh <= own.tEndHigh;
}

}  // namespace

TEST_CASE(
    "the viewshed filter's block bounds hold each target's own, over the block's heights "
    "and over the wider heights of shared corners",
    "[visibility]") {
    // Rough random terrain on 33 m and 100 m cells (E of 0.3 to 7 m, varying by half
    // across a block near the observer), every target against its block's bound.
    // A block bound at its corners' mean envelope fails here on most targets, one
    // whose lengths ignore the way to the block's interior on some.
    constexpr int kBlock = 16;
    for (const double cellDeg : {0.0003, 0.0009}) {
        INFO("cell " << cellDeg << "°");
        const auto owned = makeRoundTerrain(384, 352, 17, 0.0, 7.0, 46.0, cellDeg);
        const Terrain terrain = owned->terrain(1.0, 0.13);
        const World world = owned->world(terrain);
        const HoleTiles holes(terrain.heights);
        const glm::dvec2 observer(20.3, 30.7);
        const double ground = *surfaceHeight(terrain.heights, observer.x, observer.y);
        const auto eye = pointAboveGround(terrain, world, observer, 150.0);
        REQUIRE(eye.has_value());
        const SightOrigin origin = SightOrigin::at(terrain, world, *eye);
        const CurvedEarthFilter filter(terrain, holes, world, origin, observer, ground + 150.0,
                                       0.0);
        int blocks = 0, bounded = 0, sharedBounded = 0, targets = 0, failed = 0;
        for (int j0 = 0; j0 + kBlock < terrain.heights.height(); j0 += kBlock)
            for (int i0 = 0; i0 + kBlock < terrain.heights.width(); i0 += kBlock) {
                const MinMax z =
                    sampleRange(terrain.heights, i0, j0, i0 + kBlock - 1, j0 + kBlock - 1);
                // The block's own heights, and wider ones as its corners' neighbours
                // give (lower below, higher above, a different width at each corner).
                const auto own = filter.blockBound(i0, j0, i0 + kBlock - 1, j0 + kBlock - 1,
                                                   double(z.min), double(z.max));
                std::array<CurvedEarthFilter::CornerLines, 4> corners;
                for (int c = 0; c < 4; ++c)
                    corners[std::size_t(c)] = filter.cornerLines(
                        i0 + (c % 2) * kBlock, j0 + (c / 2) * kBlock, double(z.min) - 40.0 * c,
                        double(z.max) + 25.0 * (3 - c));
                const auto shared =
                    filter.blockBound(i0, j0, i0 + kBlock, j0 + kBlock,
                                      {&corners[0], &corners[1], &corners[2], &corners[3]});
                ++blocks, bounded += own.has_value(), sharedBounded += shared.has_value();
                for (int j = j0; j < j0 + kBlock; ++j)
                    for (int i = i0; i < i0 + kBlock; ++i) {
                        const glm::dvec2 g(i, j);
                        const double h = terrain.heights.at(i, j);
                        const auto mine =
                            filter.boundAt(g, h, world.worldFromGrid(glm::dvec3(g, h)));
                        if (!mine) continue;
                        ++targets;
                        for (const auto& block : {own, shared})
                            if (block && !holds(*block, *mine)) {
                                ++failed;
                                std::fprintf(stderr,
                                             "target %d,%d: own e %.4f, block e %.4f, ends "
                                             "%.9f / %.9f .. %.9f\n",
                                             i, j, mine->e, block->e, mine->tEndLow, block->tEndLow,
                                             block->tEndHigh);
                            }
                    }
            }
        std::fprintf(stderr,
                     "cell %g: %d targets, %d of %d blocks bounded, %d from shared corners\n",
                     cellDeg, targets, bounded, blocks, sharedBounded);
        CHECK(failed == 0);
        // About half the blocks are bounded as blocks (the rest, near the observer,
        // have corners too far apart for one bound), so the check is not empty.
        CHECK(targets > 10000);
        CHECK(bounded > 20);
        CHECK(sharedBounded > 20);
    }
}
