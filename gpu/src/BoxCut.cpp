#include <terracast/gpu/BoxCut.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include <terracast/core/Check.h>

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
void forEachChild(const Terrain& terrain, const NodeInfo& n, F&& f) {
    const int l = n.level - 1;
    const int size = 1 << cellLog2(terrain, l);
    const int nx =
        l >= 0 ? terrain.pyramid.nodesX(l) : (terrain.heights.cellsX() + size - 1) / size;
    const int ny =
        l >= 0 ? terrain.pyramid.nodesY(l) : (terrain.heights.cellsY() + size - 1) / size;
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            const int cx = 2 * n.x + dx, cy = 2 * n.y + dy;
            if (cx < nx && cy < ny) f(l, cx, cy);
        }
}

}  // namespace

CutFrame buildCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut) {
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

    CutFrame out;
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

    auto emit = [&](const NodeInfo& n) {
        (n.fullscreen ? out.fullscreenBoxes : out.rasterBoxes).push_back(n.instance);
        out.levelsUsedMin = std::min(out.levelsUsedMin, n.level);
        out.levelsUsedMax = std::max(out.levelsUsedMax, n.level);
    };
    const int top = terrain.pyramid.topLevel();
    const int finest = std::clamp(cut.finestLevel, -terrain.pyramid.tileLog2(), 0);
    const NodeInfo rootInfo = describe(terrain, v, top, 0, 0);
    if (rootInfo.drawable) {
        if (cut.mode == BoxCut::Mode::Fixed) {
            const int target = std::clamp(cut.level, -terrain.pyramid.tileLog2(), top);
            std::vector<NodeInfo> stack{rootInfo};
            while (!stack.empty()) {
                const NodeInfo n = stack.back();
                stack.pop_back();
                if (n.level == target) {
                    emit(n);
                    continue;
                }
                forEachChild(terrain, n, [&](int l, int cx, int cy) {
                    NodeInfo c = describe(terrain, v, l, cx, cy);
                    if (c.drawable) stack.push_back(c);
                });
            }
        } else {
            // Refine the largest projected box first until all are small enough or
            // the budget is spent.
            auto smaller = [](const NodeInfo& a, const NodeInfo& b) { return a.pixels < b.pixels; };
            std::priority_queue<NodeInfo, std::vector<NodeInfo>, decltype(smaller)> open(smaller);
            open.push(rootInfo);
            std::size_t done = 0;
            const std::size_t budget = std::size_t(std::max(1, cut.maxBoxes));
            std::vector<NodeInfo> children;
            while (!open.empty()) {
                const NodeInfo n = open.top();
                open.pop();
                if (n.level <= finest || !(n.pixels > cut.targetPixels)) {
                    emit(n);
                    ++done;
                    continue;
                }
                children.clear();
                forEachChild(terrain, n, [&](int l, int cx, int cy) {
                    NodeInfo c = describe(terrain, v, l, cx, cy);
                    if (c.drawable) children.push_back(c);
                });
                if (done + open.size() + children.size() > budget) {
                    emit(n);
                    ++done;
                    continue;
                }
                for (const NodeInfo& c : children) open.push(c);
            }
        }
    }
    if (out.boxCount() == 0) out.levelsUsedMin = out.levelsUsedMax = 0;
    return out;
}

}  // namespace terracast::gpu
