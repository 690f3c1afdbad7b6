// The horizon around an eye (SightHorizon.h): what it says a line clears is clear
// when the line is sampled densely over the surface, and it says so for most lines
// that are clear by more than the terrain's roughness.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include <terracast/core/HeightField.h>
#include <terracast/core/SightHorizon.h>

#include "TerrainFixtures.h"

using namespace terracast;
using namespace terracast::test;

TEST_CASE("SightHorizon: the pseudo-angle is monotone in the angle and inverted by its direction",
          "[visibility]") {
    double before = -1.0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
        const double a = 2.0 * std::numbers::pi * k / n;
        const glm::dvec2 d(std::cos(a), std::sin(a));
        const double phi = pseudoAngle(3.7 * d);
        REQUIRE(phi >= 0.0);
        REQUIRE(phi < 8.0);
        REQUIRE(phi > before);  // counter-clockwise from +x, strictly
        before = phi;
        // Within 15 % of uniform: an octant's worth of angle is about one unit.
        REQUIRE(std::abs(phi - a / (std::numbers::pi / 4.0)) < 0.15);
        const glm::dvec2 back = directionOfPseudoAngle(phi);
        REQUIRE(std::abs(back.x * d.y - back.y * d.x) < 1e-9 * glm::length(back));
        REQUIRE(glm::dot(back, d) > 0.0);
    }
    // The axes and diagonals fall on whole octants.
    REQUIRE(pseudoAngle({1.0, 0.0}) == 0.0);
    REQUIRE(pseudoAngle({1.0, 1.0}) == Approx(1.0));
    REQUIRE(pseudoAngle({0.0, 1.0}) == Approx(2.0));
    REQUIRE(pseudoAngle({-1.0, 0.0}) == Approx(4.0));
    REQUIRE(pseudoAngle({0.0, -1.0}) == Approx(6.0));
}

namespace {
/// The least clearance (line height less kMargin less the surface) of the line of
/// `slope` from the eye along `dir` over distances [from, to), sampled every
/// hundredth of a cell; +inf where no sample lies over the surface.
double clearanceOver(const HeightField& hf, glm::dvec2 eye, double zEye, glm::dvec2 dir,
                     double slope, double from, double to) {
    const glm::dvec2 u = dir / glm::length(dir);
    double least = std::numeric_limits<double>::infinity();
    for (double rho = from; rho < to; rho += 0.01) {
        const glm::dvec2 p = eye + rho * u;
        const auto ground = surfaceHeight(hf, p.x, p.y);
        if (!ground) continue;
        least = std::min(least, zEye + slope * rho - SightHorizon::kMargin - *ground);
    }
    return least;
}
}  // namespace

TEST_CASE("SightHorizon: every span it gives is clear of the surface, on rough terrain with holes",
          "[visibility]") {
    for (const unsigned seed : {3u, 17u, 29u}) {
        const OwnedTerrain t = makeRandomTerrain(181, 157, seed, seed == 17u ? 0.02 : 0.0);
        const HeightField& hf = t.grid.view();
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> ui(0.0, hf.cellsX()), uj(0.0, hf.cellsY()),
            u01(0.0, 1.0);
        // The steepest rise between neighbouring samples: the horizon's bounds are
        // loose by a few of them (a cell's highest corner, a wedge's width).
        double rise = 0.0;
        for (int j = 0; j + 1 < hf.height(); ++j)
            for (int i = 0; i + 1 < hf.width(); ++i) {
                const double here = hf.at(i, j);
                for (const double next : {double(hf.at(i + 1, j)), double(hf.at(i, j + 1))})
                    if (!std::isnan(here + next)) rise = std::max(rise, std::abs(next - here));
            }
        int eyes = 0;
        std::size_t spans = 0, queries = 0, clearLines = 0, clearLinesSpanned = 0;
        while (eyes < 6) {
            glm::dvec2 eye(ui(rng), uj(rng));
            // Every third eye on a sample, every third on a cell's edge: the cells
            // that touch the eye bound all the wedges around it.
            if (eyes % 3 == 0) eye = glm::round(eye);
            if (eyes % 3 == 1) eye.x = std::round(eye.x);
            const auto ground = surfaceHeight(hf, eye.x, eye.y);
            if (!ground) continue;
            ++eyes;
            // A low eye on rough ground: its own cell may be higher than it.
            const double zEye = *ground + (eyes % 2 ? 2.0 : 40.0);
            // A small budget for one eye: the horizon then ends before the grid does.
            const std::size_t budget = eyes == 3 ? 20000 : std::size_t(1) << 22;
            const SightHorizon horizon(hf, eye, zEye, budget);
            if (eyes == 3) REQUIRE(horizon.reach() < 150.0);
            for (int q = 0; q < 400; ++q) {
                const glm::dvec2 target(ui(rng), uj(rng));
                const glm::dvec2 dir = target - eye;
                const double length = glm::length(dir);
                if (!(length > 1.0)) continue;
                const auto hb = surfaceHeight(hf, target.x, target.y);
                if (!hb) continue;
                // Slopes around the one that reaches the target's ground.
                const double slope = (*hb - zEye) / length + 20.0 * (u01(rng) - 0.3);
                ++queries;
                const auto span = horizon.clearSpan(dir, slope, length);
                REQUIRE((span.from == 0.0 || span.from == SightHorizon::kNear));
                REQUIRE(span.to >= span.from);
                REQUIRE(span.to <= length + 1e-9);
                REQUIRE(span.to <= horizon.reach() + 1e-9);
                if (span.to > span.from) {
                    ++spans;
                    INFO("seed " << seed << " eye " << eye.x << "," << eye.y << " dir " << dir.x
                                 << "," << dir.y << " slope " << slope << " span " << span.from
                                 << ".." << span.to);
                    REQUIRE(clearanceOver(hf, eye, zEye, dir, slope, span.from, span.to) > 0.0);
                }
                // The least slope that clears the surface by two rises from kNear
                // to the end: a line of that slope is spanned nearly to its end.
                if (eyes != 3 && length > 4.0 * SightHorizon::kNear) {
                    double needed = -std::numeric_limits<double>::infinity();
                    const glm::dvec2 u = dir / length;
                    for (double rho = SightHorizon::kNear; rho < length; rho += 0.01) {
                        const auto g = surfaceHeight(hf, eye.x + rho * u.x, eye.y + rho * u.y);
                        if (g) needed = std::max(needed, (*g + 2.0 * rise - zEye) / rho);
                    }
                    ++clearLines;
                    clearLinesSpanned += horizon.clearSpan(dir, needed, length).to > 0.9 * length;
                }
            }
        }
        INFO("seed " << seed << ": " << spans << " spans of " << queries << " queries, "
                     << clearLinesSpanned << " of " << clearLines << " well-clear lines spanned");
        CHECK(spans > queries / 10);
        CHECK(clearLines > 500);
        CHECK(double(clearLinesSpanned) > 0.95 * double(clearLines));
    }
}

TEST_CASE(
    "SightHorizon: over a plane falling away from the eye, a line above it is clear all the way",
    "[visibility]") {
    // h = 100 − 3 · (distance along +i): from an eye at (10.5, 40.2), 1 m up, the
    // plane falls at 3 per cell eastwards; a line falling at 2.9 per cell eastwards
    // stays above it (by 0.1 per cell) but for the first few cells' margin.
    HeightGrid grid(200, 80);
    for (int j = 0; j < 80; ++j)
        for (int i = 0; i < 200; ++i) grid.set(i, j, float(100.0 - 3.0 * i));
    const HeightField& hf = grid.view();
    const glm::dvec2 eye(10.5, 40.2);
    const double zEye = 100.0 - 3.0 * eye.x + 1.0;
    const SightHorizon horizon(hf, eye, zEye, std::size_t(1) << 22);
    const auto span = horizon.clearSpan({1.0, 0.0}, -2.9, 150.0);
    // Near the eye the cells' planes bound the surface (a cell's highest corner at
    // its nearest distance would not pass the first cells, half a cell nearer than
    // the line's point): the line is clear from the eye on.
    CHECK(span.from == 0.0);
    CHECK(span.to == 150.0);
    // Steeper than the plane: blocked within the first cells past kNear.
    const auto steep = horizon.clearSpan({1.0, 0.0}, -3.5, 150.0);
    CHECK(steep.to < 10.0);
    // Westwards the plane rises: nothing past the near rings.
    CHECK(horizon.clearSpan({-1.0, 0.0}, 0.0, 9.0).to <= SightHorizon::kNear);

    // The eye on a sample, 1 m above it: the four cells around it rise above the eye
    // to the west. Eastwards a line falling at 2.9 per cell is clear from the eye
    // on; one falling at 3.05 per cell, under the plane past 20 cells, is not clear
    // of the near rings (their planes) nor much beyond.
    const glm::dvec2 onSample(10.0, 40.0);
    const double zOn = 100.0 - 3.0 * onSample.x + 1.0;
    const SightHorizon fromSample(hf, onSample, zOn, std::size_t(1) << 22);
    for (const double dy : {-0.3, 0.0, 0.2}) {
        const glm::dvec2 dir(1.0, dy);
        const double perCell = 1.0 / glm::length(dir);  // eastwards per cell along the line
        const auto clear = fromSample.clearSpan(dir, -2.9 * perCell, 150.0);
        CHECK(clear.from == 0.0);
        CHECK(clear.to > 100.0);
        CHECK(clearanceOver(hf, onSample, zOn, dir, -2.9 * perCell, clear.from, clear.to) > 0.0);
        const auto under = fromSample.clearSpan(dir, -3.05 * perCell, 150.0);
        CHECK(under.to < 30.0);
        CHECK(clearanceOver(hf, onSample, zOn, dir, -3.05 * perCell, under.from, under.to) > 0.0);
    }
    CHECK(fromSample.clearSpan({-1.0, 0.0}, 2.0, 9.0).from == SightHorizon::kNear);
}
