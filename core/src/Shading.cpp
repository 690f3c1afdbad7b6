#include <terracast/core/Shading.h>
#include <terracast/core/VoidFloor.h>

#include <tbb/parallel_for.h>
#include <glm/gtc/constants.hpp>

#include <terracast/core/Check.h>
#include <terracast/core/PrimaryEarthRays.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

namespace terracast {

namespace {

glm::vec4 rgb255(float r, float g, float b, float a = 255.0f) {
    return glm::vec4(r, g, b, a) / 255.0f;
}

std::optional<glm::vec4> namedColor(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (name == "white") return rgb255(255, 255, 255);
    if (name == "black") return rgb255(0, 0, 0);
    if (name == "red") return rgb255(255, 0, 0);
    if (name == "green") return rgb255(0, 255, 0);
    if (name == "blue") return rgb255(0, 0, 255);
    if (name == "yellow") return rgb255(255, 255, 0);
    if (name == "cyan") return rgb255(0, 255, 255);
    if (name == "magenta") return rgb255(255, 0, 255);
    if (name == "gray" || name == "grey") return rgb255(128, 128, 128);
    return std::nullopt;
}

bool parseNumber(const std::string& s, double& out) {
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, out);
    return ec == std::errc() && ptr == end && std::isfinite(out);
}

}  // namespace

ColorRamp ColorRamp::hypsometric(double minHeight, double maxHeight) {
    ColorRamp ramp;
    // Land: lowland green through tan and brown to rock grey and snow.
    struct Stop {
        double f;
        glm::vec4 c;
    };
    const Stop land[] = {{0.00, rgb255(66, 122, 72)},   {0.15, rgb255(118, 156, 86)},
                         {0.35, rgb255(205, 196, 128)}, {0.55, rgb255(178, 136, 88)},
                         {0.75, rgb255(140, 118, 104)}, {0.90, rgb255(190, 186, 182)},
                         {1.00, rgb255(250, 250, 252)}};
    // Blues only for real bathymetry: SRTM seas read 0 with a few metres of noise.
    const bool bathymetry = minHeight < -100.0 && maxHeight > 0.0;
    const double lo = bathymetry ? 0.0 : minHeight;
    const double span = std::max(maxHeight - lo, 1e-6);
    if (bathymetry) {
        // Bathymetry below sea level in blues.
        ramp._entries.push_back({minHeight, rgb255(20, 40, 110)});
        ramp._entries.push_back({minHeight * 0.1, rgb255(70, 120, 190)});
        ramp._entries.push_back({-1e-6, rgb255(130, 180, 220)});
    }
    for (const Stop& s : land) ramp._entries.push_back({lo + s.f * span, s.c});
    return ramp;
}

std::optional<ColorRamp> ColorRamp::parse(std::string_view text, double minHeight, double maxHeight,
                                          std::string& error) {
    ColorRamp ramp;
    std::istringstream in{std::string(text)};
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
        std::replace_if(
            line.begin(), line.end(), [](char c) { return c == ',' || c == ':' || c == '\t'; },
            ' ');
        std::istringstream fields(line);
        std::vector<std::string> f;
        for (std::string w; fields >> w;) f.push_back(w);
        if (f.empty()) continue;
        auto fail = [&](const std::string& why) {
            error = "line " + std::to_string(lineNo) + ": " + why;
            return std::nullopt;
        };
        std::string key = f[0];
        std::transform(key.begin(), key.end(), key.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        const bool nodata = key == "nv";  // the void colour (VoidFloor.h)
        double height = 0;
        if (nodata) {
        } else if (!key.empty() && key.back() == '%') {
            double pct = 0;
            if (!parseNumber(key.substr(0, key.size() - 1), pct) || pct < 0 || pct > 100)
                return fail("bad percentage '" + f[0] + "'");
            height = minHeight + pct / 100.0 * (maxHeight - minHeight);
        } else if (!parseNumber(f[0], height)) {
            return fail("expected an elevation, got '" + f[0] + "'");
        }
        glm::vec4 c;
        if (f.size() == 2) {
            auto named = namedColor(f[1]);
            if (!named) return fail("unknown colour name '" + f[1] + "'");
            c = *named;
        } else if (f.size() == 4 || f.size() == 5) {
            double v[4] = {0, 0, 0, 255};
            for (std::size_t k = 1; k < f.size(); ++k)
                if (!parseNumber(f[k], v[k - 1]) || v[k - 1] < 0 || v[k - 1] > 255)
                    return fail("colour component '" + f[k] + "' is not in 0..255");
            c = glm::vec4(float(v[0]), float(v[1]), float(v[2]), float(v[3])) / 255.0f;
        } else {
            return fail("expected 'elevation R G B [A]'");
        }
        if (nodata)
            ramp._nodata = glm::vec3(c);
        else
            ramp._entries.push_back({height, c});
    }
    if (ramp._entries.empty()) {
        error = "no colour entries";
        return std::nullopt;
    }
    std::stable_sort(ramp._entries.begin(), ramp._entries.end(),
                     [](const Entry& a, const Entry& b) { return a.height < b.height; });
    return ramp;
}

glm::vec4 compositeImagery(const std::vector<ImageryLayer>& layers, glm::dvec2 worldXY) {
    glm::vec3 rgb(0.0f);
    float alpha = 0.0f;
    for (const ImageryLayer& layer : layers) {
        const auto sample = layer.bilinear(worldXY);
        if (!sample) continue;
        const float a = sample->w;
        // Non-premultiplied "over": the new layer covers a of what lies below.
        const float outAlpha = a + alpha * (1.0f - a);
        if (outAlpha > 0.0f) rgb = (glm::vec3(*sample) * a + rgb * alpha * (1.0f - a)) / outAlpha;
        alpha = outAlpha;
    }
    return glm::vec4(rgb, alpha);
}

glm::vec3 ColorRamp::colorAt(double height) const {
    if (_entries.empty()) return glm::vec3(0.5f);
    if (!(height > _entries.front().height)) return glm::vec3(_entries.front().rgba);
    if (!(height < _entries.back().height)) return glm::vec3(_entries.back().rgba);
    const auto hi = std::upper_bound(_entries.begin(), _entries.end(), height,
                                     [](double h, const Entry& e) { return h < e.height; });
    const auto lo = hi - 1;
    const double span = hi->height - lo->height;
    const float f = span > 0 ? float((height - lo->height) / span) : 0.0f;
    return glm::vec3(glm::mix(lo->rgba, hi->rgba, f));
}

namespace {

const glm::vec3 kHorizon(0.86f, 0.90f, 0.95f);

/// The sky seen along unit direction `dir`: a gradient from the horizon's haze to
/// the zenith's blue over the elevation angle (against `up`), fading to the dark
/// of space for a camera above the atmosphere.
glm::vec3 skyColor(const glm::dvec3& dir, const ShadingOptions& options) {
    const float e = float(std::clamp(glm::dot(dir, options.up), 0.0, 1.0));
    const glm::vec3 horizon = kHorizon, zenith(0.30f, 0.50f, 0.82f);
    const glm::vec3 sky = glm::mix(horizon, zenith, std::pow(e, 0.6f));
    constexpr double kAtmosphereMeters = 100e3;
    if (!(options.cameraHeightMeters > kAtmosphereMeters)) return sky;
    const float space = float(std::min(1.0, options.cameraHeightMeters / kAtmosphereMeters - 1.0));
    return glm::mix(sky, glm::vec3(0.02f, 0.03f, 0.06f), space);
}

/// World-space normal of the hit triangle (unit, pointing up).
glm::dvec3 triangleNormal(const Terrain& terrain, const Hit& hit) {
    const HeightField& hf = terrain.heights;
    const int i = hit.i, j = hit.j;
    const Globe* globe = terrain.globe;
    const double zx = terrain.frame.exaggeration;
    auto corner = [&](int di, int dj) {
        const glm::dvec3 g(double(i + di), double(j + dj), double(hf.at(i + di, j + dj)));
        return globe ? globe->ecefAt(glm::dvec2(g), g.z * zx) : terrain.frame.worldFromGrid(g);
    };
    const glm::dvec3 p00 = corner(0, 0), p11 = corner(1, 1);
    const glm::dvec3 other = hit.triangle == 0 ? corner(1, 0) : corner(0, 1);
    glm::dvec3 n = glm::cross(other - p00, p11 - p00);
    const glm::dvec3 up = globe ? globe->normalAt({i + 0.5, j + 0.5}) : glm::dvec3(0, 0, 1);
    if (glm::dot(n, up) < 0) n = -n;
    const double len = glm::length(n);
    return len > 0 ? n / len : up;
}

/// The coarsest lattice stride level of the smooth normals: 2^L cells, with at least
/// one lattice cell across the grid, and at most 2^12 cells.
int maxNormalLevel(const HeightField& hf) {
    const int cells = std::min(hf.cellsX(), hf.cellsY());
    int level = 0;
    while (level < 12 && (2 << level) <= cells) ++level;
    return level;
}

/// The smooth gradient (dh/di, dh/dj per cell) at grid point (x, y) on the lattice of
/// stride 2^level: hornGradient at the lattice cell's four corners, bilinear between
/// them (a corner that is nodata drops out, its weight shared by the others).
/// Level 0's cell is the hit cell (cellI, cellJ), whose corners all exist.
std::optional<glm::dvec2> latticeGradient(const HeightField& hf, double x, double y, int cellI,
                                          int cellJ, int level) {
    const int stride = 1 << level;
    const int lastI = hf.width() - 1, lastJ = hf.height() - 1;
    int i0 = cellI, j0 = cellJ;
    if (level > 0) {
        i0 = std::clamp(int(std::floor(x / stride)), 0, (lastI - 1) / stride) * stride;
        j0 = std::clamp(int(std::floor(y / stride)), 0, (lastJ - 1) / stride) * stride;
    }
    const int i1 = std::min(i0 + stride, lastI), j1 = std::min(j0 + stride, lastJ);
    const double u = std::clamp((x - i0) / double(i1 - i0), 0.0, 1.0);
    const double v = std::clamp((y - j0) / double(j1 - j0), 0.0, 1.0);
    const int ci[4] = {i0, i1, i0, i1}, cj[4] = {j0, j0, j1, j1};
    const double w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
    glm::dvec2 sum(0.0);
    double weight = 0;
    for (int k = 0; k < 4; ++k) {
        if (w[k] == 0.0) continue;
        if (const auto g = hornGradient(hf, ci[k], cj[k], stride)) {
            sum += w[k] * *g;
            weight += w[k];
        }
    }
    if (!(weight > 0.0)) return std::nullopt;
    return sum / weight;
}

/// The angle a pixel at the image centre subtends, radians.
double pixelAngleRad(const Camera& camera) {
    return 2.0 * camera.tanHalfFovY() / double(camera.height);
}

std::uint8_t toByte(float v) {
    return std::uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

std::optional<glm::dvec2> hornGradient(const HeightField& hf, int i, int j, int stride) {
    const int w = hf.width(), h = hf.height();
    auto sample = [&](int a, int b) {
        return a >= 0 && a < w && b >= 0 && b < h ? double(hf.at(a, b)) : double(NAN);
    };
    const double e = sample(i, j);
    if (std::isnan(e)) return std::nullopt;
    const int s = stride;
    // a b c
    // d e f   rows j − s, j, j + s; columns i − s, i, i + s
    // g h k
    const double a = sample(i - s, j - s), b = sample(i, j - s), c = sample(i + s, j - s);
    const double d = sample(i - s, j), f = sample(i + s, j);
    const double g = sample(i - s, j + s), hh = sample(i, j + s), k = sample(i + s, j + s);
    const double all = a + b + c + d + f + g + hh + k;
    if (!std::isnan(all))
        return glm::dvec2(((c + 2 * f + k) - (a + 2 * d + g)) / (8.0 * s),
                          ((g + 2 * hh + k) - (a + 2 * b + c)) / (8.0 * s));
    auto axis = [&](double before, double after) {
        if (!std::isnan(before) && !std::isnan(after)) return (after - before) / (2.0 * s);
        if (!std::isnan(after)) return (after - e) / s;
        if (!std::isnan(before)) return (e - before) / s;
        return 0.0;
    };
    return glm::dvec2(axis(d, f), axis(b, hh));
}

glm::dvec3 shadingNormal(const Terrain& terrain, const Hit& hit, const glm::dvec3& gridPoint,
                         double footprintMeters, bool flat) {
    if (flat) return triangleNormal(terrain, hit);
    const HeightField& hf = terrain.heights;
    const Globe* globe = terrain.globe;
    const double zx = terrain.frame.exaggeration;
    // The world steps of one cell along i and j at the point, and its up.
    glm::dvec3 stepI, stepJ, up;
    if (globe) {
        const glm::dvec2 xy(gridPoint);
        const double hm = gridPoint.z * zx;
        stepI = globe->ecefAt(xy + glm::dvec2(0.5, 0.0), hm) -
                globe->ecefAt(xy - glm::dvec2(0.5, 0.0), hm);
        stepJ = globe->ecefAt(xy + glm::dvec2(0.0, 0.5), hm) -
                globe->ecefAt(xy - glm::dvec2(0.0, 0.5), hm);
        up = globe->normalAt(xy);
    } else {
        stepI = terrain.frame.worldDirFromGrid({1.0, 0.0, 0.0});
        stepJ = terrain.frame.worldDirFromGrid({0.0, 1.0, 0.0});
        up = glm::dvec3(0.0, 0.0, 1.0);
    }
    // The footprint's level: 2^L cells. Between levels the gradients blend, so the
    // shade changes smoothly with distance instead of in rings.
    const double cellMeters = std::sqrt(glm::length(stepI) * glm::length(stepJ));
    const double level =
        cellMeters > 0.0 && footprintMeters > cellMeters
            ? std::min(std::log2(footprintMeters / cellMeters), double(maxNormalLevel(hf)))
            : 0.0;
    const int l0 = int(std::floor(level));
    const double blend = level - l0;
    // Level 0's corners are the hit cell's, which all exist; a coarser lattice's
    // corners may all be holes.
    auto fine = latticeGradient(hf, gridPoint.x, gridPoint.y, hit.i, hit.j, l0);
    if (!fine) fine = latticeGradient(hf, gridPoint.x, gridPoint.y, hit.i, hit.j, 0);
    glm::dvec2 gradient = fine.value_or(glm::dvec2(0.0));
    if (blend > 0.0)
        if (const auto coarse = latticeGradient(hf, gridPoint.x, gridPoint.y, hit.i, hit.j, l0 + 1))
            gradient = glm::mix(gradient, *coarse, blend);
    glm::dvec3 n = glm::cross(stepI + (zx * gradient.x) * up, stepJ + (zx * gradient.y) * up);
    if (glm::dot(n, up) < 0) n = -n;
    const double len = glm::length(n);
    return len > 0 ? n / len : up;
}

namespace {

/// The void floor (VoidFloor.h) of a camera's rays: straight rays from the camera
/// to the raised ellipsoid (round) or the grid ray to the plane (flat).
template <class GridFn, class DirFn>
std::function<float(int, int)> voidFloor(const Terrain& terrain, const Camera& camera,
                                         GridFn grid, DirFn dir, double floorHeight) {
    if (terrain.globe)
        return [&terrain, &camera, dir, floorHeight](int x, int y) {
            return roundVoidFloorMeters(*terrain.globe, camera.position, dir(x, y),
                                        floorHeight * terrain.frame.exaggeration);
        };
    return [&terrain, grid, floorHeight](int x, int y) {
        return flatVoidFloorMeters(terrain.heights, grid(x, y), floorHeight);
    };
}

}  // namespace

RgbImage shadeFrame(const Terrain& terrain, const Camera& camera, const HitBuffer& hits,
                    const ShadingOptions& options) {
    const PrimaryGridRays rays(camera, terrain.frame);
    auto grid = [&](int x, int y) { return rays(x, y); };
    auto dir = [&](int x, int y) { return rays.worldDir(x, y); };
    const PixelRays pixelRays{grid, dir, pixelAngleRad(camera),
                              voidFloor(terrain, camera, grid, dir, options.minHeight)};
    return shadeHits(terrain, pixelRays, hits, options);
}

RgbImage shadeFrameSampled(const Terrain& terrain, const Camera& camera, const HitBuffer& hits,
                           const ShadingOptions& options, int samples, Traversal traversal) {
    TERRACAST_CHECK(validSampleCount(samples));
    if (samples == 1) return shadeFrame(terrain, camera, hits, options);
    const double tanY = camera.tanHalfFovY(), tanX = tanY * camera.aspect();
    std::vector<std::uint32_t> sum(std::size_t(camera.width) * std::size_t(camera.height) * 3, 0);
    for (int k = 0; k < samples; ++k) {
        const HitBuffer sampleHits = castFrameSample(terrain, camera, k, samples, traversal);
        auto dir = [&](int x, int y) {
            const glm::dvec2 p = subpixelPoint(x, y, k, samples);
            return glm::normalize(camera.dirThrough(p.x, p.y, tanX, tanY));
        };
        auto grid = [&](int x, int y) {
            return gridRayFromWorld(terrain.frame, {camera.position, dir(x, y)});
        };
        const PixelRays rays{grid, dir, pixelAngleRad(camera),
                             voidFloor(terrain, camera, grid, dir, options.minHeight)};
        const RgbImage image = shadeHits(terrain, rays, sampleHits, options);
        for (std::size_t p = 0; p < sum.size(); ++p) sum[p] += image.rgb[p];
    }
    RgbImage out;
    out.width = camera.width;
    out.height = camera.height;
    out.rgb.resize(sum.size());
    const auto n = std::uint32_t(samples);
    for (std::size_t p = 0; p < sum.size(); ++p) out.rgb[p] = std::uint8_t((sum[p] + n / 2) / n);
    return out;
}

RgbImage shadeHits(const Terrain& terrain, const PixelRays& rays, const HitBuffer& hits,
                   const ShadingOptions& options) {
    RgbImage img;
    img.width = hits.width;
    img.height = hits.height;
    img.rgb.resize(std::size_t(img.width) * std::size_t(img.height) * 3);
    const ColorRamp ramp =
        options.ramp ? *options.ramp : ColorRamp::hypsometric(options.minHeight, options.maxHeight);
    const glm::vec3 voidColor = ramp.nodataColor().value_or(options.voidColor);
    const double az = glm::radians(options.sunAzimuthDeg);
    const double alt = glm::radians(options.sunAltitudeDeg);
    const glm::dvec3 sun = glm::normalize(
        std::cos(alt) * (std::cos(az) * options.north + std::sin(az) * options.east) +
        std::sin(alt) * options.up);
    const glm::dvec3 sunGrid = terrain.frame.gridDirFromWorld(sun);
    const bool round = !hits.hitRays.empty();
    std::optional<EarthRayContext> earthRays;
    if (round && options.shadows) earthRays = earthRayContext(terrain);

    tbb::parallel_for(0, img.height, [&](int y) {
        TraversalStats unused;
        for (int x = 0; x < img.width; ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
            const Hit& hit = hits.hits[p];
            glm::vec3 c;
            const float voidMeters =
                hit.valid() || !rays.voidMeters ? std::nanf("") : rays.voidMeters(x, y);
            if (std::isfinite(voidMeters)) {
                // Through a hole onto the void floor: flat, and hazed like terrain.
                c = voidColor;
                if (options.hazeMeters > 0.0)
                    c = glm::mix(c, kHorizon,
                                 float(1.0 - std::exp(-double(voidMeters) / options.hazeMeters)));
            } else if (!hit.valid()) {
                c = skyColor(rays.worldDir(x, y), options);
            } else {
                const glm::dvec3 g =
                    round ? hits.hitRays[p].gridPoint() : hitPointGrid(rays.grid(x, y), hit);
                const glm::dvec3 n = shadingNormal(
                    terrain, hit, g, double(hit.t) * rays.pixelAngleRad, options.flatShading);
                double light = std::max(0.0, glm::dot(n, sun));
                if (options.shadows && light > 0.0) {
                    // Secondary ray towards the sun from just above the hit point,
                    // lifted off the exact surface: along the triangle's own normal.
                    const double lift = 1e-3 * (1.0 + std::abs(g.z));
                    if (round) {
                        const glm::dvec3 facet =
                            options.flatShading ? n : triangleNormal(terrain, hit);
                        const glm::dvec3 from =
                            terrain.globe->ecefAt(glm::dvec2(g), g.z * terrain.frame.exaggeration) +
                            (lift * terrain.frame.exaggeration) * facet;
                        const CurvedRay ray = CurvedRay::make(from, sun, facet, 0.0);
                        if (castEarthRay(terrain, *earthRays, ray, g.x, 0.0, Traversal::Pyramid,
                                         unused)
                                .hit.valid())
                            light = 0.0;
                    } else {
                        GridRay shadow;
                        shadow.origin = glm::vec3(g + glm::dvec3(0, 0, lift));
                        shadow.dir = glm::vec3(sunGrid);
                        if (castRay(terrain, shadow, Traversal::Pyramid, 0.0f, unused).valid())
                            light = 0.0;
                    }
                }
                const float shade = float(0.30 + 0.70 * light);
                c = ramp.colorAt(g.z) * shade;
                if (!options.imageryLayers.empty()) {
                    const glm::dvec3 w = terrain.frame.worldFromGrid(g);
                    const glm::vec4 drape =
                        compositeImagery(options.imageryLayers, glm::dvec2(w.x, w.y));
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
