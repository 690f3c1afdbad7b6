#pragma once
// Which pyramid boxes the GPU pass draws for a camera, and the per-box data the
// shaders need (grid-space corners, precision margins).
//
// Precision (why a start distance never exceeds the CPU's first hit):
// the CPU casts a float grid-space ray (gridRayFromWorld) and accepts hits up to
// kEdgeTolerance outside a triangle; the GPU casts its own float ray. Both rays lie
// within a world distance ρ(t) = kAbsMarginMeters + kRelMargin·t of the exact ray
// at distance t, so each box is dilated, in grid space, by
//   δ_k = ρ(tFar)·|row k of gridFromWorld| + origin rounding (8 ulp of the largest
//         grid coordinate) + CPU in-triangle tolerance (4e-5 cells, 4e-5 of the box's
//         height range in z),
// where tFar is the box's farthest corner from the camera. The fragment shader's
// slab test against that dilated box is then a lower bound of the CPU's hit
// distance with room to spare; its result is also scaled by (1 - kDistanceShrink).
// Rasterization: the triangles drawn are the box dilated by a further 2 pixels'
// worth (2 · pixel angle · tFar), so a pixel centre whose ray meets the slab box is
// well inside the rasterized area and edge rounding cannot drop it; the slab test
// discards the extra fragments.
//
// Near plane: a box whose rasterized proxy reaches closer than
// max(kNearMeters, kNearFraction · tFar) to the camera plane (which includes every
// box holding the camera) is not rasterized as a cube but drawn as a full-screen
// triangle running the same exact slab test, so the rays it can meet get their
// analytic entry distance (0 inside the box) whatever the near plane would clip.

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/EarthRays.h>
#include <terracast/core/Terrain.h>

namespace terracast::gpu {

/// How the pass cuts through the pyramid (`--boxes LEVEL` or auto).
struct BoxCut {
    enum class Mode { Fixed, Auto };
    Mode mode = Mode::Auto;
    int level = 0;             ///< Fixed: pyramid level drawn (clamped to [finest, top])
    int maxBoxes = 65536;      ///< Auto: stop refining before exceeding this many boxes
    double targetPixels = 24;  ///< Auto: refine boxes whose projected size exceeds this
    /// Auto: the finest level refined to. Levels below 0 split a pyramid tile into
    /// squares of T·2^level cells whose ranges come from the samples (clamped to
    /// one cell): the CPU's leaf walk steps through every cell of a tile the ray
    /// enters, so a start point inside the tile saves the cells before it.
    int finestLevel = -4;
};

inline constexpr double kAbsMarginMeters = 1e-3;
inline constexpr double kRelMargin = 1e-5;
inline constexpr double kCpuEdgeTolerance = 4e-5;  ///< ≥ 4 × RayCaster's kEdgeTolerance
inline constexpr float kDistanceShrink = 1.0f / (1 << 20);
inline constexpr double kNearMeters = 0.05;
inline constexpr double kNearFraction = 1e-3;

/// One box as the vertex shader reads it (per-instance attributes, 48 bytes).
struct BoxInstance {
    glm::vec4 gridXY;    ///< x0, y0, x1, y1: grid-space sample columns/rows (integers)
    glm::vec4 zRange;    ///< z0, z1 (DEM units), raster pad (world metres), unused
    glm::vec4 dilation;  ///< δx, δy (cells), δz (DEM units) of the slab box, unused
};
static_assert(sizeof(BoxInstance) == 48);

/// Per-frame constants of the pass (uniforms), all relative to the camera.
struct CutFrame {
    std::vector<BoxInstance> rasterBoxes;      ///< drawn as dilated cubes
    std::vector<BoxInstance> fullscreenBoxes;  ///< near/holding the camera: full screen
    glm::vec2 cameraCell{0.0f};                ///< floor of the camera's grid x, y (exact integers)
    glm::vec3 cameraFrac{0.0f};                ///< grid x, y minus cameraCell; grid z (DEM units)
    glm::mat3 viewFromWorld{1.0f};  ///< world offset → (α, β, γ) with X = α·r + β·u + γ·f
    glm::mat2 worldFromGridXY{1.0f};
    glm::mat2 gridFromWorldXY{1.0f};
    glm::vec3 gridPerWorld{1.0f};  ///< row norms of gridFromWorld, 1 / exaggeration
    float exaggeration = 1.0f;
    int levelsUsedMin = 0, levelsUsedMax = 0;
    std::size_t boxCount() const { return rasterBoxes.size() + fullscreenBoxes.size(); }
};

/// The work lists of a cut's refinement, kept from frame to frame by a pass that cuts
/// every frame: a 33 k-box view's lists and boxes are megabytes, whose pages fresh
/// ones fault in every frame (a fifth of the round cut's CPU time).
class CutScratch {
  public:
    CutScratch();
    ~CutScratch();
    CutScratch(CutScratch&&) noexcept;
    CutScratch& operator=(CutScratch&&) noexcept;
    struct Lists;  ///< BoxCut.cpp's
    Lists& lists() { return *_lists; }

  private:
    std::unique_ptr<Lists> _lists;
};

/// Selects the cut for `camera` (frustum-culled, empty nodes skipped) and fills
/// the per-box data. Pure CPU; the GPU pass uploads the result.
/// @attention camera.width, height > 0, 0 < fovYDeg < 180, frame.exaggeration > 0,
/// a flat terrain (terrain.globe null).
CutFrame buildCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut);
/// The same into `out` (its box vectors' storage kept) with `scratch`'s lists.
void buildCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut, CutFrame& out,
              CutScratch& scratch);

// ---- The round Earth ---------------------------------------------------------
//
// On the round Earth a pyramid box is a shell sector: the grid rect at heights
// [min, max] on the ellipsoid. Each is drawn as an oriented box that contains it
// (earthBox: its sampled corners and edges plus the sag between them), relative to
// the camera in ECEF. Why the start distance along the straight unit ray through
// the pixel centre never exceeds the CPU's hit on the same pixel: the CPU hits at
// depth z_h on its polyline (EarthRays.h), a point of the terrain inside the
// node's box; the straight ray's point at the same depth lies within
//   ρ(t) = sag bound (1.1 (5 mm + 4e-6 t), a view's) + lattice blend tolerance
//          (1.5 (2 cm + 4e-6 t), PrimaryEarthRays.h) + the Globe's map error
//          + float rounding (2e-6 t) + 1 mm
// of it, plus the refraction bend b(t) = (1 − cos κt) / κ. So each box is moved
// up by the bend at its middle distance and dilated by ρ(t_far) + half the bend's
// range over the box + the bend's change of direction across it; the slab test of
// the straight ray against that box is a lower bound of t_h. Rasterization pads
// and the near-plane rule are the flat pass's.

/// One oriented box as the round pass's vertex shader reads it (64 bytes): the
/// centre relative to the camera (ECEF metres) and the raster pad, then each unit
/// axis with the (dilated) half extent along it.
struct ObbInstance {
    glm::vec4 centre;  ///< xyz: centre − camera; w: raster pad (metres)
    glm::vec4 axisX;   ///< xyz: unit axis; w: half extent (metres)
    glm::vec4 axisY;
    glm::vec4 axisZ;
};
static_assert(sizeof(ObbInstance) == 64);

struct RoundCutFrame {
    std::vector<ObbInstance> rasterBoxes;
    std::vector<ObbInstance> fullscreenBoxes;
    glm::mat3 viewFromWorld{1.0f};  ///< ECEF offset → (α, β, γ) with X = α·r + β·u + γ·f
    int levelsUsedMin = 0, levelsUsedMax = 0;
    std::size_t boxCount() const { return rasterBoxes.size() + fullscreenBoxes.size(); }
};

/// The round pass's nodes' height ranges and oriented boxes, kept from frame to
/// frame. A node's earthBox (a lattice of geodetic conversions, about a
/// microsecond) depends on the terrain alone, and one frame's cut shares most of
/// its nodes with the last: without it the cut of a 33 k-box view took 40–70 ms
/// of CPU a frame (`terracast bench`'s cut ms). For one terrain (a DistancePass's
/// own), one thread; bounded: emptied when it outgrows kMaxNodes.
class RoundBoxCache {
  public:
    static constexpr std::size_t kMaxNodes = std::size_t(1) << 18;  ///< about 40 MiB
    struct Node {
        MinMax range;
        EarthBox box;  ///< empty when the range is
    };
    /// Node (x, y) at `level` (below 0: BoxCut::finestLevel's squares) of `terrain`,
    /// computed on first use.
    const Node& node(const Terrain& terrain, int level, int x, int y);
    std::size_t size() const { return _nodes.size(); }

  private:
    /// A table of the nodes' keys (0: an empty slot), at most half full, probed
    /// linearly from a key's hash, beside each its node's index in _nodes (kept in
    /// place: reserved for kMaxNodes): a lookup reads a slot or two and the node,
    /// where std::unordered_map's took a division and a chain of pointers (a quarter
    /// of the cut's CPU time on a 45 k-box view).
    std::vector<std::uint64_t> _keys;
    std::vector<std::uint32_t> _slotNode;
    std::vector<Node> _nodes;
    int _log2Slots = 0;
};

/// The cut of a round-Earth terrain (terrain.globe set) for `camera` (ECEF).
/// Same refinement as buildCut. `cache` (optional): nodes' boxes from earlier
/// frames of the same terrain; the cut is the same with or without it.
RoundCutFrame buildRoundCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut,
                            RoundBoxCache* cache = nullptr);
/// The same into `out` (its box vectors' storage kept) with `scratch`'s lists.
void buildRoundCut(const Terrain& terrain, const Camera& camera, const BoxCut& cut,
                   RoundBoxCache* cache, RoundCutFrame& out, CutScratch& scratch);

}  // namespace terracast::gpu
