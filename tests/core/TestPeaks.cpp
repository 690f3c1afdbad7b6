// Summits by prominence (Peaks.h) against the definition, computed by brute force:
// a summit's key saddle is the highest level at which the region of the surface at
// or above it that holds the summit also holds higher ground.
#include <algorithm>
#include <cmath>
#include <queue>
#include <random>

#include <catch2/catch.hpp>

#include <terracast/core/Peaks.h>

using namespace terracast;

namespace {

constexpr int kNeighbours[6][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}};

/// "Higher" with the sweep's tie-break (equal heights: the lower row-major index).
bool higher(const HeightGrid& g, int a, int b) {
    const HeightField hf = g.view();
    const int w = hf.width();
    const float ha = hf.at(a % w, a / w), hb = hf.at(b % w, b / w);
    return ha != hb ? ha > hb : a < b;
}

/// The prominence of sample p by its definition, or -1 if p is no summit.
double bruteProminence(const HeightGrid& g, int p) {
    const HeightField hf = g.view();
    const int w = hf.width(), h = hf.height();
    const float top = hf.at(p % w, p / w);
    std::vector<float> levels;
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
            if (!std::isnan(hf.at(i, j)) && hf.at(i, j) <= top) levels.push_back(hf.at(i, j));
    std::sort(levels.begin(), levels.end(), std::greater<>());
    levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
    float lowest = top;
    for (const float level : levels) {
        // The region of samples at or above `level` holding p: does it hold higher ground?
        std::vector<char> in(std::size_t(w) * std::size_t(h), 0);
        std::queue<int> q;
        q.push(p);
        in[std::size_t(p)] = 1;
        bool higherFound = false;
        float regionMin = top;
        while (!q.empty()) {
            const int c = q.front();
            q.pop();
            regionMin = std::min(regionMin, hf.at(c % w, c / w));
            if (c != p && higher(g, c, p)) higherFound = true;
            for (const auto& d : kNeighbours) {
                const int a = c % w + d[0], b = c / w + d[1];
                if (a < 0 || b < 0 || a >= w || b >= h) continue;
                const float v = hf.at(a, b);
                if (std::isnan(v) || v < level || in[std::size_t(b * w + a)]) continue;
                in[std::size_t(b * w + a)] = 1;
                q.push(b * w + a);
            }
        }
        if (higherFound) {
            if (level == top) return -1;  // higher ground at its own level: no summit
            return double(top) - double(level);
        }
        lowest = regionMin;
    }
    // The highest of its region (a lone sample, standing above nothing, is none).
    return top > lowest ? double(top) - double(lowest) : -1.0;
}

}  // namespace

TEST_CASE("two hills: the lower one's prominence is its height above the saddle", "[peaks]") {
    HeightGrid g(41, 21);
    for (int j = 0; j < 21; ++j)
        for (int i = 0; i < 41; ++i) {
            const double a = 100.0 * std::exp(-((i - 10) * (i - 10) + (j - 10) * (j - 10)) / 30.0);
            const double b = 80.0 * std::exp(-((i - 30) * (i - 30) + (j - 10) * (j - 10)) / 30.0);
            g.set(i, j, float(10.0 + std::max(a, b)));
        }
    const std::vector<Peak> peaks = findPeaks(g.view(), 5.0);
    REQUIRE(peaks.size() == 2);
    CHECK(peaks[0].i == 10);
    CHECK(peaks[0].highest);
    CHECK(peaks[1].i == 30);
    CHECK_FALSE(peaks[1].highest);
    CHECK(peaks[1].height == Approx(90.0));
    // The saddle lies on the row j = 10 between them, where the two hills meet.
    double saddle = 1e9;
    for (int i = 10; i <= 30; ++i) saddle = std::min(saddle, double(g.view().at(i, 10)));
    CHECK(peaks[1].prominence == Approx(90.0 - saddle).margin(1e-4));
    CHECK(findPeaks(g.view(), peaks[1].prominence + 0.01).size() == 1);
}

TEST_CASE("prominence equals its definition on random terrains with holes", "[peaks]") {
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int trial = 0; trial < 6; ++trial) {
        const int w = 14, h = 11;
        HeightGrid g(w, h);
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                float v = std::round(40.0f * u(rng));  // integers: plateaus and ties
                if (u(rng) < 0.06f) v = NAN;
                g.set(i, j, v);
            }
        const std::vector<Peak> peaks = findPeaks(g.view(), 0.0);
        std::vector<double> found(std::size_t(w * h), -1.0);
        for (const Peak& k : peaks) found[std::size_t(k.j * w + k.i)] = k.prominence;
        for (int p = 0; p < w * h; ++p) {
            if (std::isnan(g.view().at(p % w, p / w))) continue;
            INFO("trial " << trial << " sample " << p % w << "," << p / w);
            CHECK(found[std::size_t(p)] == Approx(bruteProminence(g, p)));
        }
        for (std::size_t k = 1; k < peaks.size(); ++k)
            CHECK(peaks[k - 1].prominence >= peaks[k].prominence);
    }
}
