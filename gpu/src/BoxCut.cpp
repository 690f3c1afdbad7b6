#include <terracast/gpu/BoxCut.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <terracast/core/Check.h>
#include <terracast/core/EarthRays.h>
#include <terracast/core/Wgs84.h>

namespace terracast::gpu {

namespace {

/// Everything about the camera the per-node tests need, in double.
struct View {
    glm::dvec3 camGrid;
    glm::dmat3 viewFromWorld;  // world offset → (α, β, γ)
    glm::dmat2 worldFromGridXY;
    glm::dvec3 gridPerWorld;
    glm::dvec3 originEps;  // grid units per axis
    double exaggeration;
    double tanX, tanY;  // half extents of the image plane at γ = 1
    double pixelAngle;  // radians per pixel at the image centre
    int cellsX, cellsY;
};

/// A node of the pyramid with what the cut needs to know about it.
struct NodeInfo {
    int level = 0, x = 0, y = 0;
    bool drawable = false;  // non-empty and in the view frustum
    bool fullscreen = false;
    double pixels = 0;  // projected size heuristic (Auto)
    BoxInstance instance{};
};

/// The same for the round Earth (its box an oriented one).
struct RoundNodeInfo {
    int level = 0, x = 0, y = 0;
    bool drawable = false;
    bool fullscreen = false;
    double pixels = 0;
    ObbInstance instance{};
};

glm::dvec3 worldOffset(const View& v, glm::dvec3 gridOffset) {
    const glm::dvec2 xy = v.worldFromGridXY * glm::dvec2(gridOffset.x, gridOffset.y);
    return {xy.x, xy.y, gridOffset.z * v.exaggeration};
}

/// Rounds a positive margin up so the float the shader sees is not smaller.
float roundUp(double x) { return float(x * (1.0 + 1e-6)); }

/// Cells per side of a box at `level` (log2): level 0 is the pyramid's tile, a
/// negative level a square inside one (see BoxCut::finestLevel).
int cellLog2(const Terrain& terrain, int level) { return terrain.pyramid.tileLog2() + level; }

/// The height range of box (x, y) at `level`: the pyramid's node, or below level
/// 0 the range of every valid sample the box's cells touch (border samples
/// included, as the pyramid's boxes; empty if none is valid).
MinMax boxRange(const Terrain& terrain, int level, int x, int y) {
    if (level >= 0) return terrain.pyramid.node(level, x, y);
    const HeightField& hf = terrain.heights;
    const int shift = cellLog2(terrain, level);
    const int i0 = x << shift, j0 = y << shift;
    const int i1 = std::min((x + 1) << shift, hf.cellsX());
    const int j1 = std::min((y + 1) << shift, hf.cellsY());
    return sampleRange(hf, i0, j0, i1, j1);
}

NodeInfo describe(const Terrain& terrain, const View& v, int level, int x, int y) {
    NodeInfo n;
    n.level = level;
    n.x = x;
    n.y = y;
    const MinMax mm = boxRange(terrain, level, x, y);
    if (mm.empty()) return n;
    const int shift = cellLog2(terrain, level);
    const double x0 = double(x << shift), y0 = double(y << shift);
    const double x1 = double(std::min((x + 1) << shift, v.cellsX));
    const double y1 = double(std::min((y + 1) << shift, v.cellsY));
    const glm::dvec3 lo(x0, y0, double(mm.min)), hi(x1, y1, double(mm.max));

    // Farthest corner distance, size and closest-point distance (world metres).
    double tFar = 0;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 g((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
        tFar = std::max(tFar, glm::length(worldOffset(v, g - v.camGrid)));
    }
    const double rho = kAbsMarginMeters + kRelMargin * tFar;
    glm::dvec3 delta = rho * v.gridPerWorld + v.originEps;
    delta.x += kCpuEdgeTolerance;
    delta.y += kCpuEdgeTolerance;
    delta.z += kCpuEdgeTolerance * (hi.z - lo.z);
    const double pad = 2.0 * v.pixelAngle * (tFar + rho) + rho;  // world metres
    const glm::dvec3 proxy = delta + pad * v.gridPerWorld;

    bool allBehind = true, allLeft = true, allRight = true, allBelow = true, allAbove = true;
    double minGamma = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 g((c & 1) ? hi.x + proxy.x : lo.x - proxy.x,
                           (c & 2) ? hi.y + proxy.y : lo.y - proxy.y,
                           (c & 4) ? hi.z + proxy.z : lo.z - proxy.z);
        const glm::dvec3 s = v.viewFromWorld * worldOffset(v, g - v.camGrid);
        allBehind = allBehind && s.z <= 0;
        allLeft = allLeft && s.x < -v.tanX * s.z;
        allRight = allRight && s.x > v.tanX * s.z;
        allBelow = allBelow && s.y < -v.tanY * s.z;
        allAbove = allAbove && s.y > v.tanY * s.z;
        minGamma = std::min(minGamma, s.z);
    }
    if (allBehind || allLeft || allRight || allBelow || allAbove) return n;
    n.drawable = true;
    n.fullscreen = minGamma < std::max(kNearMeters, kNearFraction * tFar);

    const glm::dvec3 closest = glm::clamp(v.camGrid, lo, hi);
    const double dist = glm::length(worldOffset(v, closest - v.camGrid));
    const double diag = glm::length(worldOffset(v, hi - lo));
    n.pixels = dist > 0 ? diag / dist / v.pixelAngle : std::numeric_limits<double>::infinity();

    n.instance.gridXY = glm::vec4(float(x0), float(y0), float(x1), float(y1));
    n.instance.zRange = glm::vec4(mm.min, mm.max, roundUp(pad), 0.0f);
    n.instance.dilation = glm::vec4(roundUp(delta.x), roundUp(delta.y), roundUp(delta.z), 0.0f);
    return n;
}

template <typename F>
void forEachChild(const Terrain& terrain, int level, int x, int y, F&& f) {
    const int l = level - 1;
    const int size = 1 << cellLog2(terrain, l);
    const int nx =
        l >= 0 ? terrain.pyramid.nodesX(l) : (terrain.heights.cellsX() + size - 1) / size;
    const int ny =
        l >= 0 ? terrain.pyramid.nodesY(l) : (terrain.heights.cellsY() + size - 1) / size;
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            const int cx = 2 * x + dx, cy = 2 * y + dy;
            if (cx < nx && cy < ny) f(l, cx, cy);
        }
}

/// The cut through the pyramid: `describe(level, x, y)` says whether a node is
/// drawable and how big it looks (Info: level, drawable, pixels); `emit` takes the
/// nodes drawn. Fixed: every drawable node at the level; Auto: the largest
/// projected node refined first until all are small enough or the budget is spent.
/// A node the refinement may split, by its projected size: the queue orders these
/// pairs, the nodes (up to 100 bytes) stay put.
struct Open {
    double pixels;
    std::size_t index;
    bool operator<(const Open& o) const { return pixels < o.pixels; }
};

/// A refinement's work lists for nodes of type Info.
template <typename Info>
struct NodeLists {
    std::vector<Info> nodes, children;
    std::vector<Open> open;  ///< a max-heap (std::push_heap)
};

}  // namespace

struct CutScratch::Lists {
    NodeLists<NodeInfo> flat;
    NodeLists<RoundNodeInfo> round;
};

CutScratch::CutScratch() : _lists(std::make_unique<Lists>()) {}
CutScratch::~CutScratch() = default;
CutScratch::CutScratch(CutScratch&&) noexcept = default;
CutScratch& CutScratch::operator=(CutScratch&&) noexcept = default;

namespace {

template <typename Describe, typename Emit, typename Info>
void selectNodes(const Terrain& terrain, const BoxCut& cut, Describe&& describe, Emit&& emit,
                 NodeLists<Info>& lists) {
    const int top = terrain.pyramid.topLevel();
    const int finest = std::clamp(cut.finestLevel, -terrain.pyramid.tileLog2(), 0);
    const Info rootInfo = describe(top, 0, 0);
    if (!rootInfo.drawable) return;
    std::vector<Info>& nodes = lists.nodes;
    nodes.assign(1, rootInfo);
    if (cut.mode == BoxCut::Mode::Fixed) {
        const int target = std::clamp(cut.level, -terrain.pyramid.tileLog2(), top);
        while (!nodes.empty()) {  // a stack
            const Info n = nodes.back();
            nodes.pop_back();
            if (n.level == target) {
                emit(n);
                continue;
            }
            forEachChild(terrain, n.level, n.x, n.y, [&](int l, int cx, int cy) {
                Info c = describe(l, cx, cy);
                if (c.drawable) nodes.push_back(c);
            });
        }
        return;
    }
    std::vector<Open>& open = lists.open;
    open.assign(1, Open{rootInfo.pixels, 0});
    std::size_t done = 0;
    const std::size_t budget = std::size_t(std::max(1, cut.maxBoxes));
    std::vector<Info>& children = lists.children;
    while (!open.empty()) {
        std::pop_heap(open.begin(), open.end());
        const Info n = nodes[open.back().index];
        open.pop_back();
        if (n.level <= finest || !(n.pixels > cut.targetPixels)) {
            emit(n);
            ++done;
            continue;
        }
        children.clear();
        forEachChild(terrain, n.level, n.x, n.y, [&](int l, int cx, int cy) {
            Info c = describe(l, cx, cy);
            if (c.drawable) children.push_back(c);
        });
        if (done + open.size() + children.size() > budget) {
            emit(n);
            ++done;
            continue;
        }
        for (const Info& c : children) {
            open.push_back({c.pixels, nodes.size()});
            std::push_heap(open.begin(), open.end());
            nodes.push_back(c);
        }
    }
}

}  // namespace

CutFrame buildCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut) {
    CutFrame out;
    CutScratch scratch;
    buildCut(terrain, camera, cut, out, scratch);
    return out;
}

void buildCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut, CutFrame& out,
              CutScratch& scratch) {
    TERRACAST_CHECK(camera.width > 0 && camera.height > 0);
    TERRACAST_CHECK(camera.fovYDeg > 0 && camera.fovYDeg < 180);
    TERRACAST_CHECK(terrain.frame.exaggeration > 0);
    const GridFrame& frame = terrain.frame;
    const HeightField& hf = terrain.heights;

    View v;
    v.camGrid = frame.gridFromWorld(camera.position);
    v.viewFromWorld = glm::inverse(glm::dmat3(camera.right, camera.up, camera.forward));
    v.worldFromGridXY = frame.xyFromGrid;
    const glm::dmat2 gridFromWorldXY = glm::inverse(frame.xyFromGrid);
    // Row k of gridFromWorld bounds how far grid coordinate k moves per world metre.
    v.gridPerWorld = glm::dvec3(std::hypot(gridFromWorldXY[0][0], gridFromWorldXY[1][0]),
                                std::hypot(gridFromWorldXY[0][1], gridFromWorldXY[1][1]),
                                1.0 / frame.exaggeration);
    v.exaggeration = frame.exaggeration;
    v.tanY = camera.tanHalfFovY();
    v.tanX = v.tanY * camera.aspect();
    v.pixelAngle = 2.0 * v.tanY / double(camera.height);
    v.cellsX = hf.cellsX();
    v.cellsY = hf.cellsY();
    const MinMax root = terrain.pyramid.root();
    const double zExtent =
        root.empty() ? 0.0 : std::max(std::abs(double(root.min)), std::abs(double(root.max)));
    constexpr double kUlp = 1.0 / double(1 << 24);
    v.originEps =
        8.0 * kUlp *
            (glm::abs(v.camGrid) + glm::dvec3(double(v.cellsX), double(v.cellsY), zExtent)) +
        glm::dvec3(1e-6);

    out.rasterBoxes.clear();
    out.fullscreenBoxes.clear();
    const glm::dvec2 cell = glm::floor(glm::dvec2(v.camGrid.x, v.camGrid.y));
    out.cameraCell = glm::vec2(cell);
    out.cameraFrac =
        glm::vec3(float(v.camGrid.x - cell.x), float(v.camGrid.y - cell.y), float(v.camGrid.z));
    out.viewFromWorld = glm::mat3(v.viewFromWorld);
    out.worldFromGridXY = glm::mat2(frame.xyFromGrid);
    out.gridFromWorldXY = glm::mat2(gridFromWorldXY);
    out.gridPerWorld = glm::vec3(v.gridPerWorld);
    out.exaggeration = float(frame.exaggeration);
    out.levelsUsedMin = std::numeric_limits<int>::max();
    out.levelsUsedMax = std::numeric_limits<int>::min();

    selectNodes(
        terrain, cut, [&](int l, int x, int y) { return describe(terrain, v, l, x, y); },
        [&](const NodeInfo& n) {
            (n.fullscreen ? out.fullscreenBoxes : out.rasterBoxes).push_back(n.instance);
            out.levelsUsedMin = std::min(out.levelsUsedMin, n.level);
            out.levelsUsedMax = std::max(out.levelsUsedMax, n.level);
        },
        scratch.lists().flat);
    if (out.boxCount() == 0) out.levelsUsedMin = out.levelsUsedMax = 0;
}

}  // namespace terracast::gpu

// ---- The round Earth ---------------------------------------------------------

namespace terracast::gpu {

namespace {

struct RoundView {
    glm::dvec3 camera;
    glm::dmat3 viewFromWorld;
    glm::dvec3 up;  // local vertical at the camera (the bend's plane)
    double curvature = 0;
    double tanX = 1, tanY = 1, pixelAngle = 1;
    double maxDirLength = 1;
    double mapError = 0;
    KnotSchedule schedule;
};

/// The bend of a level refracted ray at distance t (EarthRays.h's arc); steeper rays
/// bend less.
double bendAt(double curvature, double t) {
    if (curvature == 0.0) return 0.0;
    const double s = std::sin(0.5 * curvature * t);
    return std::abs(2.0 * s * s / curvature);
}

RoundBoxCache::Node nodeBox(const Terrain& terrain, int level, int x, int y) {
    RoundBoxCache::Node node;
    node.range = boxRange(terrain, level, x, y);
    if (node.range.empty()) return node;
    const int shift = cellLog2(terrain, level);
    const double x0 = double(x << shift), y0 = double(y << shift);
    const double x1 = double(std::min((x + 1) << shift, terrain.heights.cellsX()));
    const double y1 = double(std::min((y + 1) << shift, terrain.heights.cellsY()));
    node.box = earthBox(*terrain.globe, x0, y0, x1, y1, double(node.range.min),
                        double(node.range.max), terrain.frame.exaggeration);
    return node;
}

RoundNodeInfo describeRound(const RoundView& v, const RoundBoxCache::Node& node, int level, int x,
                            int y) {
    RoundNodeInfo n;
    n.level = level;
    n.x = x;
    n.y = y;
    const EarthBox& box = node.box;
    if (node.range.empty() || box.empty()) return n;
    n.drawable = true;
    if (!std::isfinite(box.halfExtent.x)) {
        // Outside the CRS's domain somewhere: every ray starts at the camera.
        n.fullscreen = true;
        n.pixels = 0;
        n.instance.centre = glm::vec4(0.0f);
        n.instance.axisX = glm::vec4(1, 0, 0, 1e30f);
        n.instance.axisY = glm::vec4(0, 1, 0, 1e30f);
        n.instance.axisZ = glm::vec4(0, 0, 1, 1e30f);
        return n;
    }
    const glm::dvec3 offset = box.centre - v.camera;
    const double dist = glm::length(offset);
    const double radius = glm::length(box.halfExtent);
    const double tNear = std::max(0.0, dist - radius), tFar = dist + radius;
    // The straight ray's lead over the polyline and the bend (BoxCut.h).
    const double rho = v.schedule.sagBound(tFar, v.maxDirLength) + 1.5 * (0.02 + 4e-6 * tFar) +
                       v.mapError + 2e-6 * tFar + kAbsMarginMeters;
    // The bend of the rays towards the box: (k cos e / R) t² / 2 along the unit
    // "down" across them, i.e. about (k / R) t² / 2 times the unnormalised `across`
    // (CurvedRay), continuous in the direction.
    glm::dvec3 down(0.0);
    if (dist > 0.0) {
        const glm::dvec3 u = offset / dist;
        down = -(v.up - glm::dot(v.up, u) * u);
    }
    const double bNear = bendAt(v.curvature, tNear), bFar = bendAt(v.curvature, tFar);
    const double angular = dist > radius ? std::min(1.0, radius / dist) : 1.0;
    const double bendSlack = 0.5 * (bFar - bNear) + 2.0 * bFar * angular;
    const glm::dvec3 centre = offset - 0.5 * (bNear + bFar) * down;
    const glm::dvec3 half = box.halfExtent + glm::dvec3(rho + bendSlack);
    const double pad = 2.0 * v.pixelAngle * (tFar + rho) + rho;

    // Frustum: cull when every corner of the padded box is outside one side.
    bool allBehind = true, allLeft = true, allRight = true, allBelow = true, allAbove = true;
    double minGamma = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 local((c & 1) ? half.x + pad : -half.x - pad,
                               (c & 2) ? half.y + pad : -half.y - pad,
                               (c & 4) ? half.z + pad : -half.z - pad);
        const glm::dvec3 s = v.viewFromWorld * (centre + box.axes * local);
        allBehind = allBehind && s.z <= 0;
        allLeft = allLeft && s.x < -v.tanX * s.z;
        allRight = allRight && s.x > v.tanX * s.z;
        allBelow = allBelow && s.y < -v.tanY * s.z;
        allAbove = allAbove && s.y > v.tanY * s.z;
        minGamma = std::min(minGamma, s.z);
    }
    if (allBehind || allLeft || allRight || allBelow || allAbove) {
        n.drawable = false;
        return n;
    }
    n.fullscreen = minGamma < std::max(kNearMeters, kNearFraction * tFar);
    // The camera's closest point of the box, for its projected size.
    const glm::dvec3 local = glm::transpose(box.axes) * (-centre);
    const glm::dvec3 closest = glm::clamp(local, -box.halfExtent, box.halfExtent);
    const double near = glm::length(local - closest);
    n.pixels =
        near > 0 ? 2.0 * radius / near / v.pixelAngle : std::numeric_limits<double>::infinity();
    auto axis = [&](int k, double h) {
        const glm::dvec3 a = box.axes[k];
        return glm::vec4(float(a.x), float(a.y), float(a.z), roundUp(h));
    };
    n.instance.centre = glm::vec4(float(centre.x), float(centre.y), float(centre.z), roundUp(pad));
    n.instance.axisX = axis(0, half.x);
    n.instance.axisY = axis(1, half.y);
    n.instance.axisZ = axis(2, half.z);
    return n;
}

}  // namespace

const RoundBoxCache::Node& RoundBoxCache::node(const Terrain& terrain, int level, int x, int y) {
    // Levels from -tileLog2 up; node indices below 2^28 (a grid side is at most 2^20
    // samples, io/Limits.h).
    TERRACAST_DCHECK(level > -64 && level < 64 && x >= 0 && y >= 0 && x < (1 << 28) &&
                     y < (1 << 28));
    const std::uint64_t key =
        std::uint64_t(level + 64) << 56 | std::uint64_t(y) << 28 | std::uint64_t(x);  // not 0
    auto slotOf = [&](std::uint64_t k) {  // Fibonacci hashing, then the first free or equal
        const std::size_t mask = (std::size_t(1) << _log2Slots) - 1;
        std::size_t slot = std::size_t((k * 0x9E3779B97F4A7C15ULL) >> (64 - _log2Slots));
        while (_keys[slot] != 0 && _keys[slot] != k) slot = (slot + 1) & mask;
        return slot;
    };
    if (_log2Slots > 0)
        if (const std::size_t slot = slotOf(key); _keys[slot] == key)
            return _nodes[_slotNode[slot]];
    if (_nodes.size() >= kMaxNodes) {
        _nodes.clear();
        std::fill(_keys.begin(), _keys.end(), 0);
    }
    if (_nodes.capacity() < kMaxNodes) _nodes.reserve(kMaxNodes);  // nodes stay in place
    if (2 * (_nodes.size() + 1) > _keys.size()) {  // grow the table, at most half full
        const std::vector<std::uint64_t> keys = std::exchange(_keys, {});
        const std::vector<std::uint32_t> slotNode = std::exchange(_slotNode, {});
        _log2Slots = std::max(12, _log2Slots + 1);
        _keys.assign(std::size_t(1) << _log2Slots, 0);
        _slotNode.assign(_keys.size(), 0);
        for (std::size_t old = 0; old < keys.size(); ++old) {
            if (keys[old] == 0) continue;
            const std::size_t slot = slotOf(keys[old]);
            _keys[slot] = keys[old];
            _slotNode[slot] = slotNode[old];
        }
    }
    const std::size_t slot = slotOf(key);
    _keys[slot] = key;
    _slotNode[slot] = std::uint32_t(_nodes.size());
    _nodes.push_back(nodeBox(terrain, level, x, y));
    return _nodes.back();
}

RoundCutFrame buildRoundCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut,
                            RoundBoxCache* cache) {
    RoundCutFrame out;
    CutScratch scratch;
    buildRoundCut(terrain, camera, cut, cache, out, scratch);
    return out;
}

void buildRoundCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut,
                   RoundBoxCache* cache, RoundCutFrame& out, CutScratch& scratch) {
    TERRACAST_CHECK(terrain.globe != nullptr);
    TERRACAST_CHECK(camera.width > 0 && camera.height > 0);
    TERRACAST_CHECK(camera.fovYDeg > 0 && camera.fovYDeg < 180);
    RoundView v;
    v.camera = camera.position;
    v.viewFromWorld = glm::inverse(glm::dmat3(camera.right, camera.up, camera.forward));
    const glm::dvec3 llh = wgs84::lonLatHeightFromEcef(camera.position);
    v.up = wgs84::normalAt(llh.x, llh.y);
    v.curvature = effectiveRefraction(terrain.refraction, llh.z) / wgs84::kMeanRadiusMeters;
    v.tanY = camera.tanHalfFovY();
    v.tanX = v.tanY * camera.aspect();
    v.pixelAngle = 2.0 * v.tanY / double(camera.height);
    v.maxDirLength = std::sqrt(1.0 + v.tanX * v.tanX + v.tanY * v.tanY);
    v.mapError = terrain.globe->mapErrorMeters();
    v.schedule = KnotSchedule::make(*terrain.globe, v.maxDirLength, KnotSchedule::Use::View);

    out.rasterBoxes.clear();
    out.fullscreenBoxes.clear();
    out.viewFromWorld = glm::mat3(v.viewFromWorld);
    out.levelsUsedMin = std::numeric_limits<int>::max();
    out.levelsUsedMax = std::numeric_limits<int>::min();
    selectNodes(
        terrain, cut,
        [&](int l, int x, int y) {
            if (cache) return describeRound(v, cache->node(terrain, l, x, y), l, x, y);
            return describeRound(v, nodeBox(terrain, l, x, y), l, x, y);
        },
        [&](const RoundNodeInfo& n) {
            (n.fullscreen ? out.fullscreenBoxes : out.rasterBoxes).push_back(n.instance);
            out.levelsUsedMin = std::min(out.levelsUsedMin, n.level);
            out.levelsUsedMax = std::max(out.levelsUsedMax, n.level);
        },
        scratch.lists().round);
    if (out.boxCount() == 0) out.levelsUsedMin = out.levelsUsedMax = 0;
}

}  // namespace terracast::gpu
