#include <terracast/core/ViewshedOverlay.h>

#include <algorithm>
#include <atomic>

#include <tbb/parallel_for.h>

#include <terracast/core/Visibility.h>

namespace terracast {

ViewshedTintStats tintViewshed(RgbImage& image, const Terrain& viewTerrain, const Camera& camera,
                               const HitBuffer& hits, const Terrain& real,
                               const World& realWorld, glm::dvec3 observer) {
    const HoleTiles holes(real.heights);
    const SightOrigin origin = SightOrigin::at(real, realWorld, observer);
    const PrimaryGridRays rays(camera, viewTerrain.frame);
    const bool round = !hits.hitRays.empty();
    std::atomic<std::uint64_t> pixels{0}, visible{0};
    tbb::parallel_for(0, image.height, [&](int y) {
        TraversalStats stats;
        std::uint64_t tested = 0, seen = 0;
        for (int x = 0; x < image.width; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
            const Hit& hit = hits.hits[p];
            if (!hit.valid()) continue;
            // The grid point hit: (i, j, height not exaggerated).
            const glm::dvec3 g = round ? hits.hitRays[p].gridPoint() : hitPointGrid(rays(x, y), hit);
            const bool clear =
                SightLine(real, holes, realWorld, origin, realWorld.worldFromGrid(g), glm::dvec2(g))
                    .clear(stats);
            ++tested;
            seen += clear;
            std::uint8_t* c = &image.rgb[p * 3];
            if (clear) {
                // Towards amber (255, 176, 0) by 45 %.
                c[0] = std::uint8_t(0.55 * c[0] + 0.45 * 255.0);
                c[1] = std::uint8_t(0.55 * c[1] + 0.45 * 176.0);
                c[2] = std::uint8_t(0.55 * c[2]);
            } else {
                for (int k = 0; k < 3; ++k) c[k] = std::uint8_t(0.45 * c[k]);
            }
        }
        pixels += tested;
        visible += seen;
    });
    return {pixels.load(), visible.load()};
}

}  // namespace terracast
