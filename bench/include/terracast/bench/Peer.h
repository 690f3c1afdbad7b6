#pragma once
// Peers of `terracast bench` (DESIGN.md, "Performance is measured"): another ray
// caster a user would pick, timed on the same cameras. The harness (BenchRun.h) sees
// them through this interface; terracast_peers implements it with Embree 3 when it
// is installed, and says "not built" otherwise.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>

namespace terracast::bench {

/// A peer's acceleration structure over one terrain, built.
class PeerScene {
  public:
    virtual ~PeerScene() = default;
    /// The ways it casts primary rays ("single", "packet8"), each timed as a row.
    virtual std::vector<std::string> queries() const = 0;
    /// The hit distance per pixel of `camera` in world metres, row-major, +inf for
    /// sky, cast with query `query` (an index into queries()).
    virtual std::vector<float> castFrame(const Camera& camera, std::size_t query) const = 0;
    virtual double buildSeconds() const = 0;
    /// Bytes the peer allocated for the scene.
    virtual double allocatedBytes() const = 0;
};

/// A peer the bench may build: its name in the table, what its scene would take,
/// and how to build it (over the flat Earth's terrain it was opened for).
struct Peer {
    std::string name;  ///< "embree grid"
    double estimatedBytes = 0;
    std::function<Result<std::unique_ptr<PeerScene>>()> build;
};

/// What opening the peers gave: the peers, or why there are none.
struct OpenedPeers {
    std::vector<Peer> peers;
    std::string note;  ///< e.g. "not built: install libembree-dev and reconfigure"
};

/// The peers `names` asks for (--peers: embree-grid, embree-triangles; "none" and
/// empty names are skipped) over `terrain` (the flat Earth: the peers' world frame).
/// Fails for an unknown name.
Result<OpenedPeers> openPeers(const std::vector<std::string>& names, const Terrain& terrain);

}  // namespace terracast::bench
