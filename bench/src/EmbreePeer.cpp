#include <terracast/bench/EmbreePeer.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <embree3/rtcore.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <terracast/core/Timing.h>

namespace terracast::bench {

namespace {

/// Hole-free tiles of this many cells become one RTCGrid each.
constexpr int kGridTile = 64;
constexpr int kScreenTile = 16;  // as terracast's castFrame

bool cellValid(const HeightField& h, int i, int j) {
    return std::isfinite(h.at(i, j)) && std::isfinite(h.at(i + 1, j)) &&
           std::isfinite(h.at(i, j + 1)) && std::isfinite(h.at(i + 1, j + 1));
}

struct Vertex {
    float x, y, z;
};

Vertex worldVertex(const Terrain& t, int i, int j) {
    const float h = t.heights.at(i, j);
    const glm::dvec3 w = t.frame.worldFromGrid({double(i), double(j), std::isfinite(h) ? h : 0.0});
    return {float(w.x), float(w.y), float(w.z)};
}

}  // namespace

const char* toString(EmbreeGeometry geometry) {
    return geometry == EmbreeGeometry::Grid ? "grid" : "triangles";
}

const char* toString(EmbreeQuery query) {
    return query == EmbreeQuery::Single ? "rtcIntersect1" : "rtcIntersect8";
}

double estimatedEmbreeBytes(const Terrain& terrain, EmbreeGeometry geometry) {
    const double samples = double(terrain.heights.width()) * double(terrain.heights.height());
    const double triangles =
        2.0 * double(terrain.heights.cellsX()) * double(terrain.heights.cellsY());
    // Vertices (12 B each) plus what Embree allocated per triangle beyond them
    // (`terracast bench`): about 9 B for grids (their BVH, 16384² synth), 48 B for a
    // mesh (indices and BVH, Alps mosaic).
    if (geometry == EmbreeGeometry::Triangles) return samples * 12.0 + triangles * 48.0;
    return samples * 12.0 + triangles * 9.0;
}

struct EmbreeScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::atomic<std::int64_t> bytes{0};
    std::string error;

    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }

    static void onError(void* user, RTCError code, const char* message) {
        auto* self = static_cast<Impl*>(user);
        if (self->error.empty())
            self->error = std::string("Embree error ") + std::to_string(int(code)) + ": " +
                          (message ? message : "");
    }
    static bool onMemory(void* user, ssize_t delta, bool) {
        static_cast<Impl*>(user)->bytes += std::int64_t(delta);
        return true;
    }
};

EmbreeScene::EmbreeScene(std::unique_ptr<Impl> impl) : _impl(std::move(impl)) {}
EmbreeScene::~EmbreeScene() = default;

double EmbreeScene::embreeBytes() const { return double(_impl->bytes.load()); }

Result<std::unique_ptr<EmbreeScene>> EmbreeScene::build(const Terrain& terrain,
                                                        EmbreeGeometry geometry) {
    using Out = Result<std::unique_ptr<EmbreeScene>>;
    const auto start = SteadyClock::now();
    auto impl = std::make_unique<Impl>();
    impl->device = rtcNewDevice(nullptr);
    if (!impl->device) return Out::failure("Embree: cannot create a device");
    rtcSetDeviceErrorFunction(impl->device, &Impl::onError, impl.get());
    rtcSetDeviceMemoryMonitorFunction(impl->device, &Impl::onMemory, impl.get());
    impl->scene = rtcNewScene(impl->device);

    const HeightField& h = terrain.heights;
    const int w = h.width(), ht = h.height();
    const int cx = h.cellsX(), cy = h.cellsY();
    std::size_t gridPrimitives = 0, triangles = 0;

    // One vertex buffer for every geometry of the scene, filled once. Embree splits a
    // grid quad (v0 v1 v2 v3 = (x,y) (x+1,y) (x+1,y+1) (x,y+1)) along v1–v3;
    // terracast's diagonal runs (i, j)–(i+1, j+1). Storing the columns mirrored
    // (vertex column x = sample column w-1-i) maps one onto the other; the mesh's
    // indices follow the same layout (Embree's triangles are two-sided).
    auto vertexIndex = [w](int i, int j) {
        return std::size_t(j) * std::size_t(w) + std::size_t(w - 1 - i);
    };
    const std::size_t vertexCount = std::size_t(w) * std::size_t(ht);
    // +4 bytes: Embree reads the last vertex with a 16-byte load.
    // Our reference to the buffer; each geometry it is attached to holds its own.
    const std::unique_ptr<RTCBufferTy, decltype(&rtcReleaseBuffer)> vertices(
        rtcNewBuffer(impl->device, vertexCount * sizeof(Vertex) + 4), &rtcReleaseBuffer);
    auto* v = vertices ? static_cast<Vertex*>(rtcGetBufferData(vertices.get())) : nullptr;
    if (!v) return Out::failure(impl->error.empty() ? "Embree: out of memory" : impl->error);
    tbb::parallel_for(0, ht, [&](int j) {
        for (int i = 0; i < w; ++i) v[vertexIndex(i, j)] = worldVertex(terrain, i, j);
    });
    auto attachVertices = [&](RTCGeometry g) {
        rtcSetGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices.get(), 0,
                             sizeof(Vertex), vertexCount);
    };

    // Cells that are not covered by a grid primitive, as (i, j).
    std::vector<std::pair<int, int>> meshCells;

    if (geometry == EmbreeGeometry::Grid) {
        const int tilesX = (cx + kGridTile - 1) / kGridTile;
        const int tilesY = (cy + kGridTile - 1) / kGridTile;
        std::vector<unsigned char> tileFull(std::size_t(tilesX) * std::size_t(tilesY), 0);
        auto tile = [&](int tx, int ty) -> unsigned char& {
            return tileFull[std::size_t(ty) * std::size_t(tilesX) + std::size_t(tx)];
        };
        tbb::parallel_for(0, tilesY, [&](int ty) {
            for (int tx = 0; tx < tilesX; ++tx) {
                bool full = true;
                const int i1 = std::min((tx + 1) * kGridTile, cx),
                          j1 = std::min((ty + 1) * kGridTile, cy);
                for (int j = ty * kGridTile; j <= j1 && full; ++j)
                    for (int i = tx * kGridTile; i <= i1 && full; ++i)
                        full = std::isfinite(h.at(i, j));
                tile(tx, ty) = full;
            }
        });
        for (int ty = 0; ty < tilesY; ++ty)
            for (int tx = 0; tx < tilesX; ++tx)
                if (!tile(tx, ty))
                    for (int j = ty * kGridTile; j < std::min((ty + 1) * kGridTile, cy); ++j)
                        for (int i = tx * kGridTile; i < std::min((tx + 1) * kGridTile, cx); ++i)
                            if (cellValid(h, i, j)) meshCells.emplace_back(i, j);
        gridPrimitives = std::size_t(std::count(tileFull.begin(), tileFull.end(), 1));

        if (gridPrimitives > 0) {
            RTCGeometry g = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_GRID);
            attachVertices(g);
            auto* grids = static_cast<RTCGrid*>(rtcSetNewGeometryBuffer(
                g, RTC_BUFFER_TYPE_GRID, 0, RTC_FORMAT_GRID, sizeof(RTCGrid), gridPrimitives));
            if (!grids)
                return Out::failure(impl->error.empty() ? "Embree: out of memory" : impl->error);
            std::size_t k = 0;
            for (int ty = 0; ty < tilesY; ++ty)
                for (int tx = 0; tx < tilesX; ++tx) {
                    if (!tile(tx, ty)) continue;
                    const int i0 = tx * kGridTile, j0 = ty * kGridTile;
                    const int n = std::min(kGridTile, cx - i0), m = std::min(kGridTile, cy - j0);
                    // Vertex column 0 of this grid is sample column i0 + n.
                    grids[k].startVertexID = unsigned(vertexIndex(i0 + n, j0));
                    grids[k].stride = unsigned(w);
                    grids[k].width = static_cast<unsigned short>(n + 1);
                    grids[k].height = static_cast<unsigned short>(m + 1);
                    ++k;
                }
            rtcCommitGeometry(g);
            rtcAttachGeometry(impl->scene, g);
            rtcReleaseGeometry(g);
        }
    } else {
        for (int j = 0; j < cy; ++j)
            for (int i = 0; i < cx; ++i)
                if (cellValid(h, i, j)) meshCells.emplace_back(i, j);
    }

    if (!meshCells.empty()) {
        RTCGeometry g = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        attachVertices(g);
        auto* idx = static_cast<unsigned*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(unsigned), 2 * meshCells.size()));
        if (!idx) return Out::failure(impl->error.empty() ? "Embree: out of memory" : impl->error);
        tbb::parallel_for(std::size_t(0), meshCells.size(), [&](std::size_t c) {
            const auto [i, j] = meshCells[c];
            auto at = [&](int di, int dj) { return unsigned(vertexIndex(i + di, j + dj)); };
            unsigned* t = idx + 6 * c;
            // Hit::triangle 0: samples 00, 10, 11; triangle 1: 00, 11, 01.
            t[0] = at(0, 0), t[1] = at(1, 0), t[2] = at(1, 1);
            t[3] = at(0, 0), t[4] = at(1, 1), t[5] = at(0, 1);
        });
        triangles = 2 * meshCells.size();
        rtcCommitGeometry(g);
        rtcAttachGeometry(impl->scene, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(impl->scene);
    if (!impl->error.empty()) return Out::failure(impl->error);

    auto scene = std::unique_ptr<EmbreeScene>(new EmbreeScene(std::move(impl)));
    scene->_gridPrimitives = gridPrimitives;
    scene->_triangles = triangles;
    scene->_buildSeconds = secondsSince(start);
    return Out(std::move(scene));
}

std::vector<float> EmbreeScene::castFrame(const Camera& camera, EmbreeQuery query) const {
    const int w = camera.width, h = camera.height;
    std::vector<float> t(std::size_t(w) * std::size_t(h), std::numeric_limits<float>::infinity());
    const RTCScene scene = _impl->scene;
    const float inf = std::numeric_limits<float>::infinity();
    auto setRay = [&](int x, int y, float& ox, float& oy, float& oz, float& dx, float& dy,
                      float& dz) {
        const WorldRay r = camera.primaryRay(x, y);
        ox = float(r.origin.x), oy = float(r.origin.y), oz = float(r.origin.z);
        dx = float(r.dir.x), dy = float(r.dir.y), dz = float(r.dir.z);
    };
    tbb::parallel_for(
        tbb::blocked_range2d<int>(0, h, kScreenTile, 0, w, kScreenTile),
        [&](const tbb::blocked_range2d<int>& r) {
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            if (query == EmbreeQuery::Single) {
                for (int y = r.rows().begin(); y < r.rows().end(); ++y)
                    for (int x = r.cols().begin(); x < r.cols().end(); ++x) {
                        RTCRayHit rh{};
                        setRay(x, y, rh.ray.org_x, rh.ray.org_y, rh.ray.org_z, rh.ray.dir_x,
                               rh.ray.dir_y, rh.ray.dir_z);
                        rh.ray.tnear = 0.0f;
                        rh.ray.tfar = inf;
                        rh.ray.mask = ~0u;
                        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                        rtcIntersect1(scene, &context, &rh);
                        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
                            t[std::size_t(y) * std::size_t(w) + std::size_t(x)] = rh.ray.tfar;
                    }
                return;
            }
            context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
            for (int y = r.rows().begin(); y < r.rows().end(); ++y)
                for (int x0 = r.cols().begin(); x0 < r.cols().end(); x0 += 8) {
                    alignas(32) RTCRayHit8 rh{};
                    alignas(32) int valid[8];
                    for (int k = 0; k < 8; ++k) {
                        const int x = x0 + k;
                        valid[k] = x < r.cols().end() ? -1 : 0;
                        setRay(std::min(x, r.cols().end() - 1), y, rh.ray.org_x[k], rh.ray.org_y[k],
                               rh.ray.org_z[k], rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
                        rh.ray.tnear[k] = 0.0f;
                        rh.ray.tfar[k] = inf;
                        rh.ray.mask[k] = ~0u;
                        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                    }
                    rtcIntersect8(valid, scene, &context, &rh);
                    for (int k = 0; k < 8; ++k)
                        if (valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID)
                            t[std::size_t(y) * std::size_t(w) + std::size_t(x0 + k)] =
                                rh.ray.tfar[k];
                }
        });
    return t;
}

}  // namespace terracast::bench
