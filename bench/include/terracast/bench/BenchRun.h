#pragma once
// The benchmark of `terracast bench` (DESIGN.md, "Performance is measured, not
// asserted"): fixed cameras derived from the dataset, every traversal mode on each,
// one or both Earth models side by side, and the peers on the flat Earth's cameras.
// The command opens the dataset and prints the report (BenchReport.h); what is timed
// and how is here, reachable from a test.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <terracast/bench/Peer.h>
#include <terracast/core/Camera.h>
#include <terracast/core/CameraPlacement.h>
#include <terracast/core/FrameLoop.h>
#include <terracast/core/Result.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast::bench {

/// A bench camera and its name in the table.
struct NamedCamera {
    std::string name;
    Camera camera;
};

/// The fixed camera set of `site` for a width × height image: "overview" (the
/// default view), "oblique" (a low view from the southern edge looking north, with
/// the horizon) and "nadir" (straight down over the centre, about 200 cells across
/// the image height). Fails when a camera cannot be placed (placeCamera).
Result<std::vector<NamedCamera>> benchCameras(const PlacementSite& site, int width, int height);
/// The names benchCameras gives, in its order.
inline constexpr const char* kBenchCameraNames[] = {"overview", "oblique", "nadir"};

/// One Earth model of the dataset: its terrain and world frame.
struct BenchModel {
    std::string earth;  ///< "round" or "flat" (a DEM without CRS is always flat)
    Terrain terrain;
    const World* world = nullptr;
    double minHeight = 0;  ///< the dataset's valid heights (DatasetInfo)
    double maxHeight = 0;
};

/// What to run.
struct BenchSetup {
    int width = 1280;  ///< pixels
    int height = 720;
    int frames = 5;  ///< timed frames per camera and mode (after one warm-up frame)
    std::vector<TraversalMode> modes;
    /// The cameras to time (names of benchCameras); empty: all of them.
    std::vector<std::string> cameras;
    /// The frame loop of a mode (the GPU pass for the raster modes); a loop that
    /// falls back to another mode (no GL) is skipped: its row would repeat another.
    std::function<FrameLoop(const Terrain&, TraversalMode)> openLoop;
    /// The peers to build and time beside the flat Earth (openPeers), or why none.
    Result<OpenedPeers> peers = OpenedPeers{};
    bool peersAsked = false;   ///< --peers named a peer (for the "not run" note)
    double peerMemoryGiB = 0;  ///< a peer's budget; 0: 60 % of physical memory
    std::string dumpDir;       ///< --dump-frames: each flat camera for castcost
    std::string cachePath;     ///< the DEM cache the dumps name
};

/// One row of the table: a camera in a mode (or a peer's query) on one Earth.
struct BenchRow {
    std::string earth;  ///< "round" or "flat"
    std::string camera, mode;
    double frameMs = 0, gpuMs = 0, cutMs = 0, castMs = 0, mrays = 0, cellsPerRay = 0,
           cellsPerPixel = 0, nodesPerRay = 0, skyPercent = 0, speedup = 0;
    /// The CPU cast with nothing else running: for the raster modes the same start
    /// distances cast again after the pipelined frames, so that llvmpipe's pass for
    /// the next frame no longer shares the cores (it would run on a GPU). Equal to
    /// castMs where there is no GPU pass.
    double castAloneMs = 0;
    /// Peer rows: the median over frames of the peer's frame ms divided by
    /// raster+pyramid's cast alone of the same camera, timed right after it. Pairs
    /// next to each other in time cancel this machine's drifts in speed.
    double pairedSpeedup = 0;
    std::size_t boxes = 0;
    double agree = -1;  ///< fraction of pixels equal to the first mode's (compareDepths)
    bool peer() const { return mode.rfind("embree", 0) == 0; }
};

/// A peer's preparation: what building its acceleration structure cost.
struct PeerSummary {
    std::string name;
    double buildSeconds = 0;
    double allocatedMiB = 0;
    double rssMiB = 0;  ///< process resident memory with the peer's scene built
    std::string note;   ///< why it did not run, when it did not
};

/// What a run measured.
struct BenchResults {
    std::vector<BenchRow> rows;  ///< camera by camera, each camera's rows in run order
    std::vector<PeerSummary> peers;
    std::string gpuSummary;  ///< the GPU pass's context, "" without one
    double rssMiB = 0;       ///< resident memory after terracast's modes
    double peakMiB = 0;
    double peakWithPeersMiB = 0;
};

/// Runs every model's cameras in every mode, then the peers on the flat model's
/// cameras. Fails when a camera cannot be placed, the GPU pass fails mid-run, a
/// frame dump cannot be written, or a peer name is unknown.
Result<BenchResults> runBench(const BenchSetup& setup, const std::vector<BenchModel>& models);

}  // namespace terracast::bench
