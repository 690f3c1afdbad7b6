#include <terracast/core/Renderer.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <glm/gtc/constants.hpp>

#include <terracast/core/Check.h>

namespace terracast {

std::vector<float> HitBuffer::distance() const {
    std::vector<float> d(hits.size());
    std::transform(hits.begin(), hits.end(), d.begin(), [](const Hit& h) { return h.t; });
    return d;
}

namespace {

struct TileGrid {
    int tilesX, tilesY, size;
    int count() const { return tilesX * tilesY; }
};

/// Runs `perPixel(x, y, stats)` over screen tiles, dynamically scheduled.
template <typename F>
void forEachPixelTiled(int width, int height, int tileSize, CastStats& total, F&& perPixel) {
    const TileGrid grid{(width + tileSize - 1) / tileSize, (height + tileSize - 1) / tileSize,
                        tileSize};
    tbb::enumerable_thread_specific<CastStats> local;
    tbb::parallel_for(
        tbb::blocked_range<int>(0, grid.count(), 1),
        [&](const tbb::blocked_range<int>& range) {
            CastStats& stats = local.local();
            for (int tile = range.begin(); tile != range.end(); ++tile) {
                const int x0 = (tile % grid.tilesX) * tileSize;
                const int y0 = (tile / grid.tilesX) * tileSize;
                const int x1 = std::min(x0 + tileSize, width), y1 = std::min(y0 + tileSize, height);
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x) perPixel(x, y, stats);
            }
        },
        tbb::simple_partitioner());
    for (const CastStats& s : local) {
        total.traversal += s.traversal;
        total.skyPixelsSkipped += s.skyPixelsSkipped;
        total.raysStartedFromBuffer += s.raysStartedFromBuffer;
    }
}

}  // namespace

HitBuffer castFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
                    CastStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    TERRACAST_CHECK(camera.width > 0 && camera.height > 0);
    HitBuffer out;
    out.width = camera.width;
    out.height = camera.height;
    out.hits.assign(std::size_t(camera.width) * std::size_t(camera.height), Hit{});
    const bool useStart = !options.startDistance.empty();
    if (useStart) TERRACAST_CHECK_EQ(options.startDistance.size(), out.hits.size());

    CastStats total;
    const PrimaryGridRays rays(camera, terrain.frame);
    forEachPixelTiled(camera.width, camera.height, std::max(1, options.tileSize), total,
                      [&](int x, int y, CastStats& s) {
                          const std::size_t p =
                              std::size_t(y) * std::size_t(camera.width) + std::size_t(x);
                          float tStart = 0.0f;
                          if (useStart) {
                              tStart = options.startDistance[p];
                              if (!(tStart < std::numeric_limits<float>::infinity())) {
                                  ++s.skyPixelsSkipped;
                                  return;
                              }
                              tStart = std::max(tStart, 0.0f);
                              ++s.raysStartedFromBuffer;
                          }
                          const GridRay ray = rays(x, y);
                          out.hits[p] = castRay(terrain, ray, options.traversal, tStart,
                                                s.traversal, useStart ? options.startLevel : -1);
                      });
    total.castMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = total;
    return out;
}

GridRay orthoRay(const Terrain& terrain, glm::dvec2 gridXY) {
    const HeightField& hf = terrain.heights;
    // CRS round trips may land a border sample a rounding error outside.
    constexpr double kSlack = 1e-6;  // cells
    auto clampAxis = [](double v, int cells) {
        if (v < 0.0 && v >= -kSlack) return 0.0;
        if (v > double(cells) && v <= double(cells) + kSlack) return double(cells);
        return v;
    };
    const MinMax root = terrain.pyramid.root();
    const float top = root.empty() ? 0.0f : root.max;
    GridRay ray;
    ray.origin =
        glm::vec3(float(clampAxis(gridXY.x, hf.cellsX())), float(clampAxis(gridXY.y, hf.cellsY())),
                  top + 1.0f + 1e-3f * std::abs(top));
    ray.dir = glm::vec3(terrain.frame.gridDirFromWorld({0.0, 0.0, -1.0}));
    return ray;
}

HitBuffer castOrtho(const Terrain& terrain, int width, int height,
                    const std::function<glm::dvec2(int x, int y)>& gridXY, Traversal traversal,
                    CastStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    HitBuffer out;
    out.width = width;
    out.height = height;
    out.hits.assign(std::size_t(width) * std::size_t(height), Hit{});
    tbb::enumerable_thread_specific<TraversalStats> local;
    tbb::parallel_for(0, height, [&](int y) {
        TraversalStats& s = local.local();
        for (int x = 0; x < width; ++x) {
            const glm::dvec2 g = gridXY(x, y);
            if (!std::isfinite(g.x) || !std::isfinite(g.y)) continue;
            const GridRay ray = orthoRay(terrain, g);
            Hit hit = castRay(terrain, ray, traversal, 0.0f, s);
            if (!hit.valid()) {
                // On a cell edge the walk picks the cell to the right/below; the
                // cells to the left/above share the point.
                const float ox = ray.origin.x, oy = ray.origin.y;
                const bool onX = ox == std::floor(ox) && ox > 0.0f;
                const bool onY = oy == std::floor(oy) && oy > 0.0f;
                for (int k = 1; k <= 3 && !hit.valid(); ++k) {
                    if (((k & 1) && !onX) || ((k & 2) && !onY)) continue;
                    GridRay shifted = ray;
                    if (k & 1) shifted.origin.x = std::nextafter(ox, 0.0f);
                    if (k & 2) shifted.origin.y = std::nextafter(oy, 0.0f);
                    hit = castRay(terrain, shifted, traversal, 0.0f, s);
                }
            }
            out.hits[std::size_t(y) * std::size_t(width) + std::size_t(x)] = hit;
        }
    });
    if (stats) {
        CastStats total;
        for (const TraversalStats& s : local) total.traversal += s;
        total.castMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        *stats = total;
    }
    return out;
}

namespace {

const glm::vec3 kHorizon(0.86f, 0.90f, 0.95f);

glm::vec3 skyColor(const glm::dvec3& dir) {
    const float e = float(std::clamp(dir.z, 0.0, 1.0));
    const glm::vec3 horizon = kHorizon, zenith(0.30f, 0.50f, 0.82f);
    return glm::mix(horizon, zenith, std::pow(e, 0.6f));
}

/// World-space normal of the hit triangle (unit, pointing up).
glm::dvec3 triangleNormal(const Terrain& terrain, const Hit& hit) {
    const HeightField& hf = terrain.heights;
    const int i = hit.i, j = hit.j;
    auto corner = [&](int di, int dj) {
        return terrain.frame.worldFromGrid(
            glm::dvec3(double(i + di), double(j + dj), double(hf.at(i + di, j + dj))));
    };
    const glm::dvec3 p00 = corner(0, 0), p11 = corner(1, 1);
    const glm::dvec3 other = hit.triangle == 0 ? corner(1, 0) : corner(0, 1);
    glm::dvec3 n = glm::cross(other - p00, p11 - p00);
    if (n.z < 0) n = -n;
    const double len = glm::length(n);
    return len > 0 ? n / len : glm::dvec3(0, 0, 1);
}

std::uint8_t toByte(float v) {
    return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

RgbImage shadeFrame(const Terrain& terrain, const Camera& camera, const HitBuffer& hits,
                    const ShadingOptions& options) {
    const PrimaryGridRays rays(camera, terrain.frame);
    const PixelRays pixelRays{[&](int x, int y) { return rays(x, y); },
                              [&](int x, int y) { return rays.worldDir(x, y); }};
    return shadeHits(terrain, pixelRays, hits, options);
}

RgbImage shadeHits(const Terrain& terrain, const PixelRays& rays, const HitBuffer& hits,
                   const ShadingOptions& options) {
    RgbImage img;
    img.width = hits.width;
    img.height = hits.height;
    img.rgb.resize(std::size_t(img.width) * std::size_t(img.height) * 3);
    const ColorRamp ramp =
        options.ramp ? *options.ramp : ColorRamp::hypsometric(options.minHeight, options.maxHeight);
    const double az = glm::radians(options.sunAzimuthDeg);
    const double alt = glm::radians(options.sunAltitudeDeg);
    const glm::dvec3 sun = glm::normalize(
        std::cos(alt) * (std::cos(az) * options.north + std::sin(az) * options.east) +
        std::sin(alt) * glm::dvec3(0, 0, 1));
    const glm::dvec3 sunGrid = terrain.frame.gridDirFromWorld(sun);

    tbb::parallel_for(0, img.height, [&](int y) {
        TraversalStats unused;
        for (int x = 0; x < img.width; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
            const Hit& hit = hits.hits[p];
            glm::vec3 c;
            if (!hit.valid()) {
                c = skyColor(rays.worldDir(x, y));
            } else {
                const GridRay ray = rays.grid(x, y);
                const glm::dvec3 g = hitPointGrid(ray, hit);
                const glm::dvec3 n = triangleNormal(terrain, hit);
                double light = std::max(0.0, glm::dot(n, sun));
                if (options.shadows && light > 0.0) {
                    // Secondary ray towards the sun from just above the hit point.
                    GridRay shadow;
                    shadow.origin = glm::vec3(g + glm::dvec3(0, 0, 1e-3 * (1.0 + std::abs(g.z))));
                    shadow.dir = glm::vec3(sunGrid);
                    if (castRay(terrain, shadow, Traversal::Pyramid, 0.0f, unused).valid())
                        light = 0.0;
                }
                const float shade = float(0.30 + 0.70 * light);
                c = ramp.colorAt(g.z) * shade;
                if (!options.imagery.empty()) {
                    const glm::dvec3 w = terrain.frame.worldFromGrid(g);
                    const glm::vec4 drape = compositeImagery(options.imagery, glm::dvec2(w.x, w.y));
                    if (drape.w > 0.0f) {
                        const float imageShade = glm::mix(
                            1.0f, shade, float(std::clamp(options.imageryShade, 0.0, 1.0)));
                        c = drape.w >= 1.0f ? glm::vec3(drape) * imageShade
                                            : glm::mix(c, glm::vec3(drape) * imageShade, drape.w);
                    }
                }
                if (options.hazeMeters > 0.0)
                    c = glm::mix(c, kHorizon,
                                 float(1.0 - std::exp(-double(hit.t) / options.hazeMeters)));
            }
            img.rgb[3 * p + 0] = toByte(c.x);
            img.rgb[3 * p + 1] = toByte(c.y);
            img.rgb[3 * p + 2] = toByte(c.z);
        }
    });
    return img;
}

}  // namespace terracast
