#pragma once
// Casting a frame's rays (DESIGN.md "CPU traversal"): every primary ray of a
// camera over all cores in screen tiles, or straight down for an ortho grid, with
// optional GPU start distances. What the hits look like is Shading.h's.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/Terrain.h>

namespace terracast {

/// Per-pixel results of casting a frame's primary rays.
struct HitBuffer {
    int width = 0;
    int height = 0;
    std::vector<Hit> hits;  ///< row-major, row 0 at the top
    /// Round Earth: per pixel, the ray of the hit where hits[p] is valid (unspecified
    /// elsewhere); empty on a flat Earth.
    std::vector<HitRay> hitRays;
    std::vector<float> distance() const;  ///< t per pixel, +inf for sky
};

/// Options for casting primary rays.
struct CastOptions {
    Traversal traversal = Traversal::Pyramid;
    /// Optional per-pixel start distances (world metres along the unit primary ray,
    /// row-major, width × height), e.g. from the GPU box pass. Must never exceed the
    /// true first hit; +inf means no box covers the pixel: sky, no CPU work.
    std::span<const float> startDistance;
    /// Pyramid level a walk from a start distance begins at (see castRay).
    int startLevel = 0;
    int tileSize = 16;  ///< screen tile edge in pixels, scheduled dynamically (flat Earth;
                        ///< the round Earth's tiles are PrimaryEarthRays' lattice cells)
};

/// Counters and time of one frame's cast.
struct CastStats {
    TraversalStats traversal;
    std::uint64_t skyPixelsSkipped = 0;  ///< pixels the start buffer marked as sky
    std::uint64_t raysStartedFromBuffer = 0;
    double castMs = 0;
};

/// Casts every primary ray of `camera` over all cores (screen tiles, TBB). On the
/// round Earth (terrain.globe) the rays are PrimaryEarthRays' curves.
HitBuffer castFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
                    CastStats* stats = nullptr);

/// The same into `out`, whose buffers are kept where they already have the frame's
/// size (a frame loop's steady state: a fresh 44 MB buffer of the round Earth at
/// 1280 × 720 costs its page faults and fill every frame).
void castFrame(const Terrain& terrain, const Camera& camera, const CastOptions& options,
               HitBuffer& out, CastStats* stats = nullptr);

/// The most sub-pixel samples per pixel castFrameSample takes (8 × 8).
constexpr int kMaxSamples = 64;

/// True for a sample count castFrameSample takes: a square number in 1 .. kMaxSamples.
bool validSampleCount(int samples);

/// The image-plane point (pixels from the top-left) of sub-pixel sample k of
/// `samples` in pixel (x, y): stratified jitter (Cook 1986) over a √samples ×
/// √samples lattice of the pixel, one point per stratum at an offset drawn from a
/// fixed hash of (x, y, k), so renders are deterministic. One sample: the centre
/// (x + ½, y + ½). @attention validSampleCount(samples), 0 <= k < samples.
glm::dvec2 subpixelPoint(int x, int y, int k, int samples);

/// Casts sub-pixel sample k of `samples` (subpixelPoint) of every pixel of `camera`,
/// as castFrame casts the centres (the round Earth's rays too), but from the camera
/// with no start distances: a GPU start distance is conservative for the ray through
/// the pixel centre the box pass rasterised, not for another ray through the pixel
/// (a box smaller than a pixel, far away, can cover the sample and no pixel centre:
/// even the least start over a 3 × 3 neighbourhood could skip its hit). The walks
/// from the camera are exact by castRay's argument; they cost what the CPU-only
/// pyramid walk costs. With samples 1 the hits equal castFrame's without starts.
HitBuffer castFrameSample(const Terrain& terrain, const Camera& camera, int k, int samples,
                          Traversal traversal, CastStats* stats = nullptr);

/// The straight-down (orthographic) ray through grid position `gridXY` (sample
/// (i, j) at (i, j)), starting above the highest sample. Positions a rounding
/// error outside the grid are clamped onto its border.
GridRay orthoRay(const Terrain& terrain, glm::dvec2 gridXY);

/// Casts one straight-down ray per pixel through the same traversal as castFrame:
/// pixel (x, y)'s ray is orthoRay(terrain, gridXY(x, y)); a non-finite position is
/// a miss. A ray exactly on a cell edge or corner belongs to every cell there: when
/// the cell the walk picks is a hole, the neighbours sharing the point are tried,
/// so the result covers every point of the surface (DESIGN.md). Rows in parallel.
HitBuffer castOrtho(const Terrain& terrain, int width, int height,
                    const std::function<glm::dvec2(int x, int y)>& gridXY,
                    Traversal traversal = Traversal::Pyramid, CastStats* stats = nullptr);

}  // namespace terracast
