#pragma once
// What several core tests share: generated RGBA pixels and a hit-for-hit comparison.

#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>
#include <glm/glm.hpp>

#include <terracast/core/FrameCast.h>

namespace terracast::test {

/// A width × height RGBA image whose sample (c, r) is `color(c, r)`.
template <typename F>
std::vector<std::uint8_t> makePixels(int width, int height, F&& color) {
    std::vector<std::uint8_t> px(std::size_t(4 * width * height));
    for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c) {
            const glm::u8vec4 v = color(c, r);
            for (int k = 0; k < 4; ++k) px[std::size_t(4 * (r * width + c) + k)] = v[k];
        }
    return px;
}

/// The two frames hit the same triangles at the same distances, pixel by pixel (and,
/// on the round Earth, on the same segment of the curved ray).
inline void requireSameHits(const HitBuffer& a, const HitBuffer& b) {
    REQUIRE(a.hits.size() == b.hits.size());
    for (std::size_t p = 0; p < a.hits.size(); ++p) {
        INFO("pixel " << p);
        REQUIRE(a.hits[p].t == b.hits[p].t);
        REQUIRE(a.hits[p].i == b.hits[p].i);
        REQUIRE(a.hits[p].j == b.hits[p].j);
        REQUIRE(a.hits[p].triangle == b.hits[p].triangle);
        REQUIRE(a.hitRays.empty() == b.hitRays.empty());
        if (!a.hitRays.empty() && a.hits[p].valid())
            REQUIRE(a.hitRays[p].segment == b.hitRays[p].segment);
    }
}

}  // namespace terracast::test
