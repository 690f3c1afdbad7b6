#include <terracast/bench/BenchRun.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <terracast/bench/FrameDump.h>
#include <terracast/core/DepthCompare.h>
#include <terracast/core/Timing.h>

#include "ProcessMemory.h"

namespace terracast::bench {

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

double mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / double(v.size());
}

/// Per-pixel distances (+inf sky) of every camera, from the first terracast mode.
using ReferenceDistances = std::vector<std::vector<float>>;

/// One Earth model's part of the bench: its cameras, and what the peers compare with.
struct ModelRun {
    const BenchModel* model = nullptr;
    std::vector<NamedCamera> cameras;
    ReferenceDistances reference;
    std::vector<std::vector<float>> pairedStart;  ///< raster+pyramid's starts per camera
};

/// Every mode on every camera of `model`; rows appended.
Result<ModelRun> runModel(const BenchSetup& o, const BenchModel& model, std::vector<BenchRow>& rows,
                          std::string& gpuSummary) {
    using R = Result<ModelRun>;
    const int w = o.width, h = o.height;
    ModelRun run;
    run.model = &model;
    const Terrain& terrain = model.terrain;
    auto cameras = benchCameras({terrain, *model.world, model.minHeight, model.maxHeight}, w, h);
    if (!cameras) return R::failure(cameras.error());
    run.cameras = std::move(cameras).value();
    if (!o.cameras.empty())
        std::erase_if(run.cameras, [&](const NamedCamera& c) {
            return std::find(o.cameras.begin(), o.cameras.end(), c.name) == o.cameras.end();
        });
    auto& reference = run.reference;
    auto& pairedStart = run.pairedStart;
    pairedStart.resize(run.cameras.size());
    for (std::size_t c = 0; c < run.cameras.size(); ++c) {
        const NamedCamera& cam = run.cameras[c];
        double gridMs = 0;
        bool firstMode = true;
        for (TraversalMode requested : o.modes) {
            FrameLoop loop = o.openLoop(terrain, requested);
            if (loop.mode() != requested) continue;  // no GL: the fallback row would repeat
            if (!loop.gpuSummary().empty()) gpuSummary = loop.gpuSummary();
            std::vector<Camera> path(std::size_t(o.frames) + 1, cam.camera);  // +1 warm-up
            std::vector<double> frame, gpu, cut, cast, cells, cellsPixel, nodes, sky;
            std::size_t boxesDrawn = 0;
            double agree = -1;
            std::vector<float> lastStart;  // the last frame's start distances (raster modes)
            Status dumped = success();
            auto last = SteadyClock::now();
            const Status ran = loop.run(path, [&](std::size_t k, const Camera&,
                                                  const HitBuffer& hits, const FrameStats& s) {
                const auto now = SteadyClock::now();
                const double wall = std::chrono::duration<double, std::milli>(now - last).count();
                last = now;
                if (k == 0) {  // warm-up: page faults, first GL compile
                    // castcost replays the flat Earth's grid rays.
                    if (!o.dumpDir.empty() && !terrain.round() &&
                        (requested == TraversalMode::RasterPyramid || firstMode)) {
                        FrameDump dump{o.cachePath, terrain.frame, cam.camera, {}};
                        if (requested == TraversalMode::RasterPyramid)
                            dump.startDistance.assign(s.startDistance.begin(),
                                                      s.startDistance.end());
                        if (dumped) dumped = writeFrameDump(o.dumpDir, cam.name, dump);
                    }
                    if (firstMode)
                        reference.push_back(hits.distance());
                    else
                        agree = compareDepths(reference.back(), hits.distance()).fraction();
                    return;
                }
                frame.push_back(wall);
                gpu.push_back(s.gpuMs);
                cut.push_back(s.cutMs);
                cast.push_back(s.castMs);
                cells.push_back(s.cellsPerRay());
                const auto& t = s.cast.traversal;
                cellsPixel.push_back(double(t.cellsVisited) / (double(w) * double(h)));
                nodes.push_back(t.rays ? double(t.nodesVisited) / double(t.rays) : 0.0);
                sky.push_back(100.0 * s.skyFraction());
                boxesDrawn = s.boxes;
                if (k == std::size_t(o.frames))  // the last frame, outside its timing
                    lastStart.assign(s.startDistance.begin(), s.startDistance.end());
            });
            if (!ran) return R::failure(ran.error());
            if (!dumped) return R::failure(dumped.error());
            BenchRow r;
            r.earth = model.earth;
            r.camera = cam.name;
            r.mode = toString(requested);
            r.frameMs = median(frame);
            r.gpuMs = mean(gpu);
            r.cutMs = median(cut);
            r.castMs = r.castAloneMs = median(cast);
            if (!lastStart.empty()) {
                CastOptions alone;
                alone.traversal = cpuWalk(loop.mode());
                alone.startDistance = lastStart;
                std::vector<double> ms;
                HitBuffer hits;  // kept from cast to cast, as the frame loop keeps its own
                for (int k = 0; k <= o.frames; ++k) {  // the first makes the buffers
                    CastStats stats;
                    castFrame(terrain, cam.camera, alone, hits, &stats);
                    if (k == 0) continue;
                    ms.push_back(stats.castMs);
                }
                r.castAloneMs = median(ms);
                if (requested == TraversalMode::RasterPyramid)
                    pairedStart[c] = std::move(lastStart);
            }
            r.mrays = double(w) * double(h) / (r.castMs * 1e3);
            r.cellsPerRay = mean(cells);
            r.cellsPerPixel = mean(cellsPixel);
            r.nodesPerRay = mean(nodes);
            r.skyPercent = mean(sky);
            r.boxes = boxesDrawn;
            r.agree = firstMode ? 1.0 : agree;
            firstMode = false;
            if (requested == TraversalMode::Grid) gridMs = r.frameMs;
            r.speedup = gridMs > 0 ? gridMs / r.frameMs : 0.0;
            rows.push_back(r);
        }
    }
    return run;
}

/// Builds each peer's scene in turn, casts every camera with each of its queries,
/// and appends rows; one scene is alive at a time. `run.pairedStart[c]`:
/// raster+pyramid's start distances for camera c (empty: no pairs).
void runPeers(const BenchSetup& o, const std::vector<Peer>& peers, const ModelRun& run,
              std::vector<BenchRow>& rows, std::vector<PeerSummary>& summaries) {
    const double budgetGiB =
        o.peerMemoryGiB > 0 ? o.peerMemoryGiB : 0.6 * detail::physicalMemoryGiB();
    const Terrain& terrain = run.model->terrain;
    const auto& cameras = run.cameras;
    for (const Peer& peer : peers) {
        PeerSummary summary;
        summary.name = peer.name;
        const double needGiB = peer.estimatedBytes / double(1 << 30);
        if (needGiB > budgetGiB) {
            char note[160];
            std::snprintf(note, sizeof note,
                          "skipped: needs about %.1f GiB, over the %.1f GiB budget "
                          "(--peer-memory)",
                          needGiB, budgetGiB);
            summary.note = note;
            summaries.push_back(summary);
            continue;
        }
        std::fprintf(stderr, "terracast: building the %s scene (about %.1f GiB)...\n",
                     summary.name.c_str(), needGiB);
        auto scene = peer.build();
        if (!scene) {
            summary.note = scene.error();
            summaries.push_back(summary);
            continue;
        }
        summary.buildSeconds = scene.value()->buildSeconds();
        summary.allocatedMiB = scene.value()->allocatedBytes() / double(1 << 20);
        summary.rssMiB = detail::processMemory().residentMiB;
        summaries.push_back(summary);
        const auto queries = scene.value()->queries();
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            double gridMs = 0;
            for (const BenchRow& r : rows)
                if (r.camera == cameras[c].name && r.mode == "grid") gridMs = r.frameMs;
            for (std::size_t q = 0; q < queries.size(); ++q) {
                std::vector<double> ms, ratios;
                std::vector<float> distances;
                CastOptions paired;
                paired.startDistance = run.pairedStart[c];
                HitBuffer hits;
                for (int k = 0; k <= o.frames; ++k) {  // frame 0 warms up
                    const auto start = SteadyClock::now();
                    distances = scene.value()->castFrame(cameras[c].camera, q);
                    const double t = msSince(start);
                    if (k > 0) ms.push_back(t);
                    if (run.pairedStart[c].empty()) continue;
                    CastStats stats;
                    castFrame(terrain, cameras[c].camera, paired, hits, &stats);
                    if (k > 0) ratios.push_back(t / stats.castMs);
                }
                BenchRow r;
                r.earth = "flat";
                r.camera = cameras[c].name;
                r.mode = summary.name + " " + queries[q];
                r.frameMs = r.castMs = r.castAloneMs = median(ms);
                if (!ratios.empty()) r.pairedSpeedup = median(ratios);
                r.mrays = double(distances.size()) / (r.castMs * 1e3);
                r.speedup = gridMs > 0 ? gridMs / r.frameMs : 0.0;
                if (!run.reference.empty())
                    r.agree = compareDepths(run.reference[c], distances).fraction();
                rows.push_back(r);
            }
        }
    }
}

}  // namespace

Result<std::vector<NamedCamera>> benchCameras(const PlacementSite& site, int w, int h) {
    using R = Result<std::vector<NamedCamera>>;
    const World& world = site.world;
    const HeightField& heights = site.terrain.heights;
    const double exaggeration = world.exaggeration();
    const GridFrame& frame = world.mapFrame();
    const double cw = heights.width() - 1, ch = heights.height() - 1;
    auto lonLatAt = [&](double fx, double fy) {
        return world.geo().lonLatHeightFromWorld(frame.worldFromGrid({fx * cw, fy * ch, 0.0}));
    };
    auto groundAt = [&](const glm::dvec3& llh) {
        return surfaceHeightAt(heights, world, llh.x, llh.y).value_or(site.maxHeight);
    };
    std::vector<NamedCamera> cams;
    auto place = [&](const std::string& name, const CameraSpec& spec) {
        auto pose = placeCamera(site, spec, w, h);
        if (!pose) return Status::failure(pose.error());
        cams.push_back({name, cameraFromPose(world, pose.value(), spec.fovDeg, w, h)});
        return success();
    };
    if (auto ok = place("overview", CameraSpec{}); !ok) return R::failure(ok.error());

    // Oblique: from the southern edge (grid rows run south), looking north, low.
    const glm::dvec3 south = lonLatAt(0.5, 0.92);
    const double span = std::max(site.maxHeight - site.minHeight, 1.0);
    CameraSpec oblique;
    oblique.pose = GeodeticPose{
        south.y, south.x, std::max(groundAt(south), site.minHeight) + 0.15 * span, 0.0, -6.0, 0.0};
    if (auto ok = place("oblique", oblique); !ok) return R::failure(ok.error());

    // Nadir: straight down over the centre, about 200 cells across the image height.
    const glm::dvec3 centre = lonLatAt(0.5, 0.5);
    const glm::dvec3 a = frame.worldFromGrid({0.5 * cw, 0.5 * ch, 0.0});
    const glm::dvec3 b = frame.worldFromGrid({0.5 * cw + 1.0, 0.5 * ch, 0.0});
    const double cell = glm::length(b - a);
    CameraSpec nadir;
    nadir.pose =
        GeodeticPose{centre.y,
                     centre.x,
                     groundAt(centre) + 100.0 * cell / std::tan(glm::radians(22.5)) / exaggeration,
                     0.0,
                     -90.0,
                     0.0};
    if (auto ok = place("nadir", nadir); !ok) return R::failure(ok.error());
    return cams;
}

Result<BenchResults> runBench(const BenchSetup& o, const std::vector<BenchModel>& models) {
    using R = Result<BenchResults>;
    BenchResults results;
    std::vector<ModelRun> runs;
    for (const BenchModel& model : models) {
        auto run = runModel(o, model, results.rows, results.gpuSummary);
        if (!run) return R::failure(run.error());
        runs.push_back(std::move(run).value());
    }
    // The peers build their scenes in the flat map frame: they run beside the flat
    // Earth's rows, on its cameras.
    const ModelRun* flat = nullptr;
    for (const ModelRun& r : runs)
        if (r.model->earth == "flat") flat = &r;
    const auto memory = detail::processMemory();
    results.rssMiB = memory.residentMiB;
    results.peakMiB = memory.peakMiB;
    if (!o.peers) {
        if (flat) return R::failure(o.peers.error());
        results.peers.push_back(
            {"embree", 0, 0, 0, "not run: the peers cast the flat Earth (--earth flat)"});
    } else if (!o.peers->note.empty()) {
        results.peers.push_back({"embree", 0, 0, 0, o.peers->note});
    } else if (!flat) {
        if (o.peersAsked)
            results.peers.push_back(
                {"embree", 0, 0, 0, "not run: the peers cast the flat Earth (--earth flat)"});
    } else {
        runPeers(o, o.peers->peers, *flat, results.rows, results.peers);
    }
    results.peakWithPeersMiB = detail::processMemory().peakMiB;
    const auto& cameras = runs.empty() ? std::vector<NamedCamera>{} : runs.front().cameras;
    std::stable_sort(results.rows.begin(), results.rows.end(),
                     [&](const BenchRow& a, const BenchRow& b) {
                         auto rank = [&](const std::string& name) {
                             for (std::size_t c = 0; c < cameras.size(); ++c)
                                 if (cameras[c].name == name) return c;
                             return cameras.size();
                         };
                         return rank(a.camera) < rank(b.camera);
                     });
    return results;
}

}  // namespace terracast::bench
