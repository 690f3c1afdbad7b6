// Viewsheds (Visibility.h): every target's sight line on the DEM's grid, on the
// round Earth decided mostly by a filter on a flat grid lowered by the curvature
// drop (CurvedEarthFilter.h), the rest by the exact SightLine.
#include <terracast/core/Visibility.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <span>
#include <type_traits>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <terracast/core/Check.h>
#include <terracast/core/LargeBuffer.h>
#include <terracast/core/MinMaxPyramid.h>
#include <terracast/core/Wgs84.h>

#include "CurvedEarthFilter.h"
#include "SightArc.h"

namespace terracast {

namespace {
using detail::CurvedEarthFilter;
using detail::kNaN;

/// The least height above the ground at which a target over sample (i, j) is seen
/// from `observer`: 0 when it is visible there; else found from the line's profile
/// (the height that clears its worst point, a straight line's raise being
/// proportional to the fraction along it), then made exact to 5 mm by a bracket
/// around that estimate and bisection on the sight lines themselves (at the ground
/// through `filter` where it decides, as the visible mode does).
double minimumTargetHeight(const Terrain& terrain, const HoleTiles& holes, const World& world,
                           const SightOrigin& observer, const CurvedEarthFilter* filter,
                           const SightHorizon* horizon, glm::dvec2 grid, double ground,
                           bool& exactAtGround, TraversalStats& stats) {
    bool exact = false;
    auto seen = [&](double h) {
        const glm::dvec3 to = world.worldFromGrid(glm::dvec3(grid, ground + h));
        exact = true;
        // The filter at the ground only: near the least height the bisection's lines
        // graze, which the filter leaves undecided after two walks of its own.
        if (filter && h == 0.0) {
            const auto verdict = filter->test(grid, ground + h, to, false, stats);
            exact = verdict == CurvedEarthFilter::Verdict::Undecided;
            if (!exact) return verdict == CurvedEarthFilter::Verdict::Visible;
        }
        return SightLine(terrain, holes, world, observer, to, grid).clear(stats, horizon);
    };
    const bool atGround = seen(0.0);
    exactAtGround = exact;
    if (atGround) return 0.0;
    const SightLine line(terrain, holes, world, observer,
                         world.worldFromGrid(glm::dvec3(grid, ground)), grid);
    // Raising B by h raises the line over a point at fraction f by f·h on the flat
    // Earth; on the round one, to first order in L/R, by f·h (1 − s (1 − f) L / R),
    // s = (z_B + h − z_A) / L the slope of the raised line (its points move along
    // B's vertical, which leans towards B by (1 − f) L / R there; a line falling
    // towards B rises more).
    const std::vector<SightProfilePoint> profile = line.profile();
    const double length = line.lengthMeters();
    const double lean = terrain.round() ? length / wgs84::kMeanRadiusMeters : 0.0;
    const double slope = profile.size() > 1 && length > 0.0
                             ? (profile.back().lineHeight - profile.front().lineHeight) / length
                             : 0.0;
    double estimate = 0.0;
    for (const SightProfilePoint& p : profile) {
        if (!(p.fraction > 1e-9 && p.fraction < 1.0 - 1e-9) || std::isnan(p.terrainHeight))
            continue;
        const double flat = (p.terrainHeight - p.lineHeight) / p.fraction;
        if (flat > 0.0)  // (the correction is for heights to add, not the line's clearance)
            estimate = std::max(estimate,
                                flat * (1.0 + (slope + flat / length) * (1.0 - p.fraction) * lean));
    }
    // A bracket [lo, hi] (hidden at lo, seen at hi) of 5 mm around the estimate,
    // widened by steps from 5 mm growing fourfold where it does not hold, then
    // bisected: bisecting up from the ground took 15 lines and more. (The estimate
    // is exact on the flat Earth; on Mt Hood's round one it is within 2.5 mm for
    // half of the hidden targets and never 3 cm low: the knot polyline of the raised
    // line is not quite the raised polyline.)
    double lo = std::max(estimate - 0.0025, 0.0), hi = estimate + 0.0025, step = 0.005;
    if (seen(hi)) {
        while (lo > 0.0 && seen(lo)) {
            hi = lo;
            lo = std::max(lo - step, 0.0);
            step *= 4.0;
        }
    } else {
        do {
            lo = hi;
            hi += step;
            step *= 4.0;
            if (hi > 1e7) return std::numeric_limits<double>::infinity();
        } while (!seen(hi));
    }
    while (hi - lo > 0.005) {
        const double mid = 0.5 * (lo + hi);
        (seen(mid) ? hi : lo) = mid;
    }
    return hi;
}

/// A viewshed's values: float (NaN nothing to see, 1 visible, 0 hidden, or the
/// least height) or a byte per sample (VisibleCodes).
template <class T>
struct Values;
template <>
struct Values<float> {
    static constexpr float none = std::numeric_limits<float>::quiet_NaN(), hidden = 0.0f,
                           visible = 1.0f;
};
template <>
struct Values<std::uint8_t> {
    static constexpr std::uint8_t none = VisibleCodes::kNone, hidden = VisibleCodes::kHidden,
                                  visible = VisibleCodes::kVisible;
};

/// viewshed() and visibleViewshed(): the values of type T (the least heights only
/// as float).
template <class T>
std::vector<T> viewshedOf(const Terrain& terrain, const World& world,
                          const ViewshedRequest& request, ViewshedStats* stats,
                          const std::function<void(double)>& progress) {
    const auto start = std::chrono::steady_clock::now();
    const HeightField& hf = terrain.heights;
    const int w = hf.width(), h = hf.height();
    std::vector<T> out = largeBuffer(std::size_t(w) * std::size_t(h), Values<T>::none);
    const auto observer =
        pointAboveGround(terrain, world, request.observerGrid, request.observerHeightMeters);
    TERRACAST_CHECK(observer.has_value());
    // Distances are horizontal: between the points on the height reference.
    const glm::dvec3 observerBase = world.worldFromGrid(glm::dvec3(request.observerGrid, 0.0));
    auto distanceOf = [&](glm::dvec2 grid) {
        return glm::length(world.worldFromGrid(glm::dvec3(grid, 0.0)) - observerBase);
    };
    const double maxDistance = request.maxDistanceMeters;
    // Every sight line lies in the round Earth's window (CurvedEarthFilter::windowOf).
    const HoleTiles holes = [&] {
        if (!terrain.round()) return HoleTiles(hf);
        const auto box = CurvedEarthFilter::windowOf(terrain, request.observerGrid, maxDistance);
        return HoleTiles(hf, box.i0, box.j0, box.i1, box.j1);
    }();
    const SightOrigin origin = SightOrigin::at(terrain, world, *observer);
    std::optional<CurvedEarthFilter> filter;
    if (terrain.round())
        filter.emplace(terrain, holes, world, origin, request.observerGrid,
                       *surfaceHeight(hf, request.observerGrid.x, request.observerGrid.y) +
                           request.observerHeightMeters,
                       maxDistance);
    // The flat Earth's sight lines are straight over the true grid: a horizon around
    // their common end A (exactly the float start of SightLine's walk) spares each
    // the walk of most of its length (SightLine::obstruction).
    std::optional<SightHorizon> flatHorizon;
    if (!terrain.round()) {
        const glm::vec3 a(world.gridFromWorld(origin.point));
        flatHorizon.emplace(hf, glm::dvec2(a.x, a.y), double(a.z), SightHorizon::kViewshedBins);
    }
    const SightHorizon* horizon = flatHorizon ? &*flatHorizon : nullptr;
    std::atomic<std::uint64_t> targets{0}, visible{0}, exactFallbacks{0}, blockBounded{0},
        blockHidden{0};
    std::atomic<int> rowsDone{0};
    std::mutex statsMutex, progressMutex;
    TraversalStats total;
    // The visible mode of the round Earth takes its lines' bounds and the distance
    // limit per block of kBlock² samples (CurvedEarthFilter::blockBound), or per
    // quarter where the block's corners disagree: most of its targets then cost no
    // geometry of their own.
    constexpr int kBlock = 16, kHalf = kBlock / 2;
    const bool byBlocks = filter && request.mode == ViewshedMode::Visible;
    enum class Reach { Some, All, None };  // of a block's samples within the limit
    struct Block {
        /// The block's bound, else its quarters' (row-major: [j ≥ half][i ≥ half]).
        std::optional<CurvedEarthFilter::Bound> bound, quarters[4];
        Reach reach = Reach::Some;
        /// From this row on the block's targets are hidden by `witness`.
        int hiddenFrom = std::numeric_limits<int>::max();
        glm::dvec2 witness{kNaN, kNaN};
        /// The steepest line (CurvedEarthFilter::steepestLine) of rows j0 + n and below.
        std::array<double, kBlock> steepest;
        bool steepestKnown = false;
        /// A bound for all its targets: the block's, else its quarters' together
        /// (the largest envelope and sag, the earliest end of the raised walk).
        std::optional<CurvedEarthFilter::Bound> whole() const {
            if (bound) return bound;
            CurvedEarthFilter::Bound all;
            all.tEndHigh = 1.0;
            for (const auto& q : quarters) {
                if (!q) return std::nullopt;
                all.e = std::max(all.e, q->e), all.sag = std::max(all.sag, q->sag);
                all.tEndHigh = std::min(all.tEndHigh, q->tEndHigh);
            }
            return all;
        }
        const CurvedEarthFilter::Bound* at(int i, int j, int i0, int j0) const {
            if (bound) return &*bound;
            const auto& q = quarters[2 * int(j - j0 >= kHalf) + int(i - i0 >= kHalf)];
            return q ? &*q : nullptr;
        }
    };
    // Blocks share their corners' lines (CurvedEarthFilter::blockBound): block (n, m)
    // is bounded over the box [n·kBlock, (n + 1)·kBlock] × [m·kBlock, (m + 1)·kBlock],
    // a sample past its own, so that neighbours meet at a corner, whose lines are
    // taken over the heights of all the blocks around it (one geodetic inverse per
    // corner and height, where each block took eight). Blocks whose box leaves the
    // window (the distance limit's, or the grid's last row and column) take their own.
    const int blocksX = (w + kBlock - 1) / kBlock, blocksY = (h + kBlock - 1) / kBlock;
    auto sharesCorners = [&](int n, int m) {
        const CurvedEarthFilter::Window win = filter->window();
        return n * kBlock >= win.i0 && (n + 1) * kBlock <= win.i1 && m * kBlock >= win.j0 &&
               (m + 1) * kBlock <= win.j1;
    };
    // Each corner-sharing block's least and greatest target height (NaN: none), then
    // each corner's lines.
    std::vector<glm::dvec2> blockHeights;
    std::vector<CurvedEarthFilter::CornerLines> cornerLines;
    const std::size_t cornersX = std::size_t(blocksX) + 1;
    if (byBlocks) {
        blockHeights.assign(std::size_t(blocksX) * std::size_t(blocksY), glm::dvec2(kNaN));
        tbb::parallel_for(0, blocksY, [&](int m) {
            const int j0 = m * kBlock, j1 = std::min(j0 + kBlock - 1, h - 1);
            for (int n = 0; n < blocksX; ++n) {
                if (!sharesCorners(n, m)) continue;
                const int i0 = n * kBlock, i1 = std::min(i0 + kBlock - 1, w - 1);
                const MinMax z = sampleRange(hf, i0, j0, i1, j1);
                if (!z.empty())
                    blockHeights[std::size_t(m) * std::size_t(blocksX) + std::size_t(n)] =
                        glm::dvec2(z.min, z.max) + request.targetHeightMeters;
            }
        });
        cornerLines.resize(cornersX * (std::size_t(blocksY) + 1));
        tbb::parallel_for(0, blocksY + 1, [&](int b) {
            for (int a = 0; a <= blocksX; ++a) {
                glm::dvec2 z(std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity());
                for (int m = b - 1; m <= b; ++m)
                    for (int n = a - 1; n <= a; ++n)
                        if (n >= 0 && m >= 0 && n < blocksX && m < blocksY) {
                            // NaN for a block that takes its own bound, or has no target.
                            const glm::dvec2 zn =
                                blockHeights[std::size_t(m) * std::size_t(blocksX) +
                                             std::size_t(n)];
                            if (std::isnan(zn.x)) continue;
                            z = glm::dvec2(std::min(z.x, zn.x), std::max(z.y, zn.y));
                        }
                if (z.x <= z.y)
                    cornerLines[std::size_t(b) * cornersX + std::size_t(a)] =
                        filter->cornerLines(a * kBlock, b * kBlock, z.x, z.y);
            }
        });
    }
    // Blocks [n·kBlock, n·kBlock + kBlock) × [j0, j1] of the filter's window.
    auto blocksOf = [&](int j0, int j1, std::vector<Block>& blocks) {
        const CurvedEarthFilter::Window win = filter->window();
        blocks.assign(std::size_t(blocksX), Block{});
        // The bound over samples [i0, i1] × [j0, j1] clipped to the window.
        auto boundOver = [&](int i0, int bj0, int i1, int bj1)
            -> std::optional<CurvedEarthFilter::Bound> {
            i0 = std::max(i0, win.i0), i1 = std::min({i1, win.i1, w - 1});
            bj0 = std::max(bj0, win.j0), bj1 = std::min(bj1, win.j1);
            if (i0 >= i1 || bj0 >= bj1) return std::nullopt;  // per target
            const MinMax z = sampleRange(hf, i0, bj0, i1, bj1);
            if (z.empty()) return std::nullopt;
            return filter->blockBound(i0, bj0, i1, bj1, double(z.min) + request.targetHeightMeters,
                                      double(z.max) + request.targetHeightMeters);
        };
        for (std::size_t n = 0; n < blocks.size(); ++n) {
            Block& b = blocks[n];
            const int i0 = int(n) * kBlock, i1 = std::min(i0 + kBlock, w) - 1;
            if (maxDistance > 0.0) {
                const int ci0 = std::max(i0, win.i0), ci1 = std::min(i1, win.i1);
                const int cj0 = std::max(j0, win.j0), cj1 = std::min(j1, win.j1);
                if (ci0 > ci1 || cj0 > cj1) continue;
                const double reach = filter->blockReachMeters(ci0, cj0, ci1, cj1);
                double dLo = std::numeric_limits<double>::infinity(), dHi = 0.0;
                for (const int j : {cj0, cj1})
                    for (const int i : {ci0, ci1}) {
                        const double d = distanceOf(glm::dvec2(i, j));
                        dLo = std::min(dLo, d), dHi = std::max(dHi, d);
                    }
                if (dHi + reach < maxDistance) b.reach = Reach::All;
                if (dLo - reach > maxDistance) b.reach = Reach::None;
            } else {
                b.reach = Reach::All;
            }
            if (b.reach == Reach::None) continue;
            const int m = j0 / kBlock;
            if (sharesCorners(int(n), m)) {
                if (std::isnan(blockHeights[std::size_t(m) * std::size_t(blocksX) + n].x))
                    continue;  // no target
                auto corner = [&](int a, int c) {
                    return &cornerLines[std::size_t(c) * cornersX + std::size_t(a)];
                };
                b.bound = filter->blockBound(i0, j0, i0 + kBlock, j0 + kBlock,
                                             {corner(int(n), m), corner(int(n) + 1, m),
                                              corner(int(n), m + 1), corner(int(n) + 1, m + 1)});
            } else {
                b.bound = boundOver(i0, j0, i1, j1);
            }
            if (b.bound) continue;
            for (int q = 0; q < 4; ++q) {
                const int qi = i0 + (q % 2) * kHalf, qj = j0 + (q / 2) * kHalf;
                b.quarters[q] = boundOver(qi, qj, std::min(qi + kHalf - 1, i1),
                                          std::min(qj + kHalf - 1, j1));
            }
        }
    };
    // Each thread's blocks and witnesses, reused by its block rows (nothing in a
    // block row may run a TBB loop of its own: this thread could take another block
    // row there, and that row would reuse the scratch of the one it interrupted).
    struct Scratch {
        std::vector<Block> blocks;
        std::vector<glm::dvec2> columnWitness;
    };
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(0, (h + kBlock - 1) / kBlock, [&](int blockRow) {
        const int j0 = blockRow * kBlock, j1 = std::min(j0 + kBlock, h) - 1;
        Scratch& mine = scratch.local();
        std::vector<Block>& blocks = mine.blocks;
        if (byBlocks) blocksOf(j0, j1, blocks);
        TraversalStats s;
        std::uint64_t tested = 0, seen = 0, fallbacks = 0, byBlock = 0, hiddenByBlock = 0;
        // What hid each column's target in the row before (NaN: visible, none):
        // the obstructions of the targets above and above-right, tried after the
        // row's last one (a ridge crosses neighbouring lines at nearly one point).
        std::vector<glm::dvec2>& columnWitness = mine.columnWitness;
        columnWitness.assign(std::size_t(w), glm::dvec2{kNaN, kNaN});
        for (int j = j0; j <= j1; ++j) {
            bool lastHidden = false;
            glm::dvec2 witness(kNaN);  // the row's last obstruction (CurvedEarthFilter::test)
            for (int i = 0; i < w; ++i) {
                // At a block's first column, on each row: does the row's obstruction
                // hide the block's rest (CurvedEarthFilter::blockHidden)?
                if (byBlocks && i % kBlock == 0) {
                    Block& b = blocks[std::size_t(i / kBlock)];
                    const int bi1 = std::min(i + kBlock, w) - 1;
                    const auto whole = b.reach == Reach::All && j < b.hiddenFrom &&
                                               std::isfinite(witness.x)
                                           ? b.whole()
                                           : std::nullopt;
                    if (whole && filter->covers(i, j) && filter->covers(bi1, j1)) {
                        if (!b.steepestKnown)  // each row's steepest line and those below
                            for (int r = j1; r >= j0; --r)
                                b.steepest[std::size_t(r - j0)] = std::max(
                                    filter->steepestLine(i, bi1, r, request.targetHeightMeters),
                                    r < j1 ? b.steepest[std::size_t(r - j0 + 1)]
                                           : -std::numeric_limits<double>::infinity());
                        b.steepestKnown = true;
                        if (filter->blockHidden(i, j, bi1, j1, b.steepest[std::size_t(j - j0)],
                                                *whole, witness)) {
                            b.hiddenFrom = j;
                            b.witness = witness;
                        }
                    }
                    if (j >= b.hiddenFrom) {  // the block's part of the row, at once
                        for (int k = i; k <= bi1; ++k) {
                            if (std::isnan(hf.at(k, j))) continue;
                            out[std::size_t(j) * std::size_t(w) + std::size_t(k)] =
                                Values<T>::hidden;
                            columnWitness[std::size_t(k)] = b.witness;
                            ++tested, ++byBlock, ++hiddenByBlock;
                        }
                        witness = b.witness;
                        lastHidden = true;
                        i = bi1;
                        continue;
                    }
                }
                if (filter && !filter->covers(i, j)) continue;  // beyond the distance limit
                const float ground = hf.at(i, j);
                if (std::isnan(ground)) continue;
                const Block* block = byBlocks ? &blocks[std::size_t(i / kBlock)] : nullptr;
                if (block && block->reach == Reach::None) continue;
                const CurvedEarthFilter::Bound* bound =
                    block ? block->at(i, j, i - i % kBlock, j0) : nullptr;
                const glm::dvec2 grid(i, j);
                if (maxDistance > 0.0 && !(block && block->reach == Reach::All) &&
                    distanceOf(grid) > maxDistance)
                    continue;
                ++tested;
                const std::size_t p = std::size_t(j) * std::size_t(w) + std::size_t(i);
                if constexpr (std::is_same_v<T, float>) {
                    if (request.mode == ViewshedMode::MinHeight) {
                        bool exact = true;
                        const double need = minimumTargetHeight(
                            terrain, holes, world, origin, filter ? &*filter : nullptr, horizon,
                            grid, double(ground) + request.targetHeightMeters, exact, s);
                        fallbacks += exact;
                        out[p] = float(need);
                        seen += need == 0.0;
                        continue;
                    }
                }
                const double z = double(ground) + request.targetHeightMeters;
                const std::span<const glm::dvec2> above(columnWitness.data() + i,
                                                        i + 1 < w ? 2 : 1);
                std::optional<glm::dvec3> target;
                auto verdict = CurvedEarthFilter::Verdict::Undecided;
                if (bound) {
                    verdict = filter->decide(grid, z, *bound, lastHidden, s, &witness, above);
                    ++byBlock;
                } else if (filter) {
                    target = world.worldFromGrid(glm::dvec3(grid, z));
                    verdict = filter->test(grid, z, *target, lastHidden, s, &witness, above);
                }
                bool clear = verdict == CurvedEarthFilter::Verdict::Visible;
                if (verdict == CurvedEarthFilter::Verdict::Undecided) {
                    if (!target) target = world.worldFromGrid(glm::dvec3(grid, z));
                    clear =
                        SightLine(terrain, holes, world, origin, *target, grid).clear(s, horizon);
                    ++fallbacks;
                }
                lastHidden = !clear;
                columnWitness[std::size_t(i)] =
                    verdict == CurvedEarthFilter::Verdict::Hidden ? witness : glm::dvec2(kNaN);
                out[p] = clear ? Values<T>::visible : Values<T>::hidden;
                seen += clear;
            }
            const int done = ++rowsDone;
            if (progress && (done % 16 == 0 || done == h)) {
                std::lock_guard lock(progressMutex);
                progress(double(done) / double(h));
            }
        }
        targets += tested;
        visible += seen;
        exactFallbacks += fallbacks;
        blockBounded += byBlock;
        blockHidden += hiddenByBlock;
        std::lock_guard lock(statsMutex);
        total += s;
    });
    if (stats) {
        stats->targets = targets;
        stats->visible = visible;
        stats->exactFallbacks = exactFallbacks;
        stats->blockBounded = blockBounded;
        stats->blockHidden = blockHidden;
        stats->traversal = total;
        stats->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return out;
}

}  // namespace

std::vector<float> viewshed(const Terrain& terrain, const World& world,
                            const ViewshedRequest& request, ViewshedStats* stats,
                            const std::function<void(double)>& progress) {
    return viewshedOf<float>(terrain, world, request, stats, progress);
}

std::vector<std::uint8_t> visibleViewshed(const Terrain& terrain, const World& world,
                                          const ViewshedRequest& request, ViewshedStats* stats,
                                          const std::function<void(double)>& progress) {
    TERRACAST_CHECK(request.mode == ViewshedMode::Visible);
    return viewshedOf<std::uint8_t>(terrain, world, request, stats, progress);
}

}  // namespace terracast
