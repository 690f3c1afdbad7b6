#pragma once
// The peer a graphics engineer would otherwise pick for CPU ray casting: the same
// height field handed to Embree 3 (DESIGN.md, "Performance is measured").

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>

namespace terracast::bench {

/// How the surface is given to Embree. Both reproduce terracast's surface exactly
/// (DESIGN.md: two triangles per cell along the (i, j)–(i+1, j+1) diagonal, holes
/// where a corner is nodata).
enum class EmbreeGeometry {
    /// RTC_GEOMETRY_TYPE_GRID over hole-free tiles (Embree's compact height-field
    /// primitive); cells of tiles with holes go into a triangle mesh beside it.
    Grid,
    /// One RTC_GEOMETRY_TYPE_TRIANGLE mesh of every valid cell.
    Triangles,
};

/// Which Embree query casts the primary rays.
enum class EmbreeQuery {
    Single,   ///< rtcIntersect1, one ray at a time
    Packet8,  ///< rtcIntersect8 over 8 neighbouring pixels of a row (coherent context)
};

const char* toString(EmbreeGeometry geometry);
const char* toString(EmbreeQuery query);

/// Bytes of vertices, indices and BVH a scene of `geometry` would need (an estimate
/// from the cell count, for deciding whether it fits before building it).
double estimatedEmbreeBytes(const Terrain& terrain, EmbreeGeometry geometry);

/// An Embree device and committed scene of one terrain, in the world frame of
/// `terrain.frame` (single-precision coordinates relative to the DEM's centre).
class EmbreeScene {
  public:
    /// Builds the scene (multi-threaded, Embree's own TBB tasks). Errors are
    /// Embree's device errors, e.g. out of memory.
    static Result<std::unique_ptr<EmbreeScene>> build(const Terrain& terrain,
                                                      EmbreeGeometry geometry);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    /// Casts the camera's primary rays (pixel centres, as Camera::primaryRay) and
    /// returns the hit distance per pixel in world metres, row-major, +inf for sky.
    /// Screen tiles run over all cores (TBB), as terracast's own caster.
    std::vector<float> castFrame(const Camera& camera, EmbreeQuery query) const;

    double buildSeconds() const { return _buildSeconds; }
    /// Bytes Embree reported allocating (its memory monitor), geometry buffers included.
    double embreeBytes() const;
    std::size_t gridPrimitives() const { return _gridPrimitives; }
    std::size_t triangles() const { return _triangles; }

  private:
    struct Impl;
    explicit EmbreeScene(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> _impl;
    double _buildSeconds = 0;
    std::size_t _gridPrimitives = 0;
    std::size_t _triangles = 0;
};

}  // namespace terracast::bench
