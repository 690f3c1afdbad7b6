#include <terracast/core/Peaks.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace terracast {

std::vector<Peak> findPeaks(const HeightField& hf, double minProminence) {
    // Flood from the top down (the classic union-find sweep): samples join the
    // regions of their higher neighbours; where two regions meet at a sample, the one
    // with the lower summit ends there, its prominence that summit's height above
    // this saddle.
    const int w = hf.width(), h = hf.height();
    const std::size_t n = std::size_t(w) * std::size_t(h);
    std::vector<std::uint32_t> order;
    order.reserve(n);
    for (std::size_t p = 0; p < n; ++p)
        if (!std::isnan(hf.at(int(p % std::size_t(w)), int(p / std::size_t(w)))))
            order.push_back(std::uint32_t(p));
    auto heightOf = [&](std::uint32_t p) {
        return hf.at(int(p % std::uint32_t(w)), int(p / std::uint32_t(w)));
    };
    // Higher first; equal heights by index, so a plateau has one summit.
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        const float ha = heightOf(a), hb = heightOf(b);
        return ha != hb ? ha > hb : a < b;
    });
    constexpr std::uint32_t kNone = 0xffffffffu;
    std::vector<std::uint32_t> parent(n, kNone), summit(n, kNone);
    auto find = [&](std::uint32_t p) {
        std::uint32_t r = p;
        while (parent[r] != r) r = parent[r];
        while (parent[p] != r) {
            const std::uint32_t next = parent[p];
            parent[p] = r;
            p = next;
        }
        return r;
    };
    std::vector<Peak> peaks;
    auto record = [&](std::uint32_t top, double prominence, bool highest) {
        // A summit stands above its saddle: a plateau that meets higher ground at its own
        // height is none.
        if (!(prominence > 0.0 && prominence >= minProminence)) return;
        Peak k;
        k.i = int(top % std::uint32_t(w));
        k.j = int(top / std::uint32_t(w));
        k.height = heightOf(top);
        k.prominence = prominence;
        k.highest = highest;
        peaks.push_back(k);
    };
    static constexpr int kNeighbours[6][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}};
    std::vector<std::uint32_t> roots;
    for (const std::uint32_t p : order) {
        const int i = int(p % std::uint32_t(w)), j = int(p / std::uint32_t(w));
        roots.clear();
        for (const auto& d : kNeighbours) {
            const int a = i + d[0], b = j + d[1];
            if (a < 0 || b < 0 || a >= w || b >= h) continue;
            const std::uint32_t q = std::uint32_t(b) * std::uint32_t(w) + std::uint32_t(a);
            if (parent[q] == kNone) continue;  // lower, or a hole: not yet flooded
            const std::uint32_t r = find(q);
            if (std::find(roots.begin(), roots.end(), r) == roots.end()) roots.push_back(r);
        }
        parent[p] = p;
        if (roots.empty()) {  // a new summit
            summit[p] = p;
            continue;
        }
        // The region with the highest summit goes on; the others end at this saddle.
        auto higher = [&](std::uint32_t a, std::uint32_t b) {
            const float ha = heightOf(summit[a]), hb = heightOf(summit[b]);
            return ha != hb ? ha > hb : summit[a] < summit[b];
        };
        const std::uint32_t keep = *std::min_element(roots.begin(), roots.end(), higher);
        const double saddle = heightOf(p);
        for (const std::uint32_t r : roots) {
            if (r == keep) continue;
            record(summit[r], double(heightOf(summit[r])) - saddle, false);
            parent[r] = keep;
        }
        parent[p] = keep;
    }
    // What is left: one region per connected area of data, its summit the highest;
    // its lowest sample comes first in the reversed order.
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
        const std::uint32_t r = find(*it);
        if (summit[r] == kNone) continue;
        record(summit[r], double(heightOf(summit[r])) - double(heightOf(*it)), true);
        summit[r] = kNone;
    }
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
        return a.prominence != b.prominence ? a.prominence > b.prominence
                                            : (a.j != b.j ? a.j < b.j : a.i < b.i);
    });
    return peaks;
}

}  // namespace terracast
