// terracast bench: fixed cameras × every traversal mode, one table (DESIGN.md,
// "Performance is measured, not asserted").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#ifdef TERRACAST_HAVE_EMBREE
#include <terracast/bench/EmbreePeer.h>
#endif

#include <terracast/core/DepthCompare.h>

#include <terracast/io/TextFile.h>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

struct BenchOptions {
    DatasetOptions dataset;
    std::string size = "1280x720";
    int frames = 5;
    std::string modes = "grid,pyramid,raster,raster+pyramid";
    std::string boxes = "auto";
    double exaggeration = 1.0;
    std::string peers = "embree-grid,embree-triangles";
    double peerMemoryGiB = 0;  ///< 0: 60 % of physical memory
    bool json = false;
    std::string dumpDir;  ///< --dump-frames: each camera and its start distances, for castcost
    std::string earth = "round,flat";  ///< the Earth models to time, side by side
    double refraction = 0.13;
};

struct NamedCamera {
    std::string name;
    Camera camera;
};

/// The fixed camera set: the whole dataset, an oblique low view with the horizon,
/// and a nadir close-up, all derived from the dataset's own extent.
std::vector<NamedCamera> benchCameras(const io::Dataset& ds, const Terrain& terrain,
                                      const World& world, int w, int h) {
    const io::DatasetInfo& info = ds.info();
    const double exaggeration = world.exaggeration();
    const GridFrame frame = ds.gridFrame(exaggeration);
    const double cw = ds.heights().width() - 1, ch = ds.heights().height() - 1;
    auto lonLatAt = [&](double fx, double fy) {
        return ds.geo().lonLatHeightFromWorld(frame.worldFromGrid({fx * cw, fy * ch, 0.0}));
    };
    auto groundAt = [&](const glm::dvec3& llh) {
        return ds.heightAt(llh.x, llh.y).value_or(info.maxHeight);
    };
    std::vector<NamedCamera> cams;
    cams.push_back({"overview", resolveCamera(ds, terrain, world, CameraSpec{}, w, h)});

    // Oblique: from the southern edge (grid rows run south), looking north, low.
    const glm::dvec3 south = lonLatAt(0.5, 0.92);
    const double span = std::max(info.maxHeight - info.minHeight, 1.0);
    CameraSpec oblique;
    oblique.pose = GeodeticPose{
        south.y, south.x, std::max(groundAt(south), info.minHeight) + 0.15 * span, 0.0, -6.0, 0.0};
    cams.push_back({"oblique", resolveCamera(ds, terrain, world, oblique, w, h)});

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
    cams.push_back({"nadir", resolveCamera(ds, terrain, world, nadir, w, h)});
    return cams;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

double mean(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / double(v.size());
}

/// Resident and peak memory of this process in MiB (/proc/self/status).
std::pair<double, double> memoryMiB() {
    std::ifstream in("/proc/self/status");
    double rss = 0, hwm = 0;
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("VmRSS:", 0) == 0) rss = std::stod(line.substr(6)) / 1024.0;
        if (line.rfind("VmHWM:", 0) == 0) hwm = std::stod(line.substr(6)) / 1024.0;
    }
    return {rss, hwm};
}

struct Row {
    std::string earth;  ///< "round" or "flat"
    std::string camera, mode;
    double frameMs = 0, gpuMs = 0, castMs = 0, mrays = 0, cellsPerRay = 0, cellsPerPixel = 0,
           nodesPerRay = 0, skyPercent = 0, speedup = 0;
    /// The CPU cast with nothing else running: for the raster modes the same start
    /// distances cast again after the pipelined frames, so that llvmpipe's pass for
    /// the next frame no longer shares the cores (it would run on a GPU). Equal to
    /// castMs where there is no GPU pass.
    double castAloneMs = 0;
    /// Embree rows: the median over frames of Embree's frame ms divided by
    /// raster+pyramid's cast alone of the same camera, timed right after it. Pairs
    /// next to each other in time cancel this machine's drifts in speed.
    double pairedSpeedup = 0;
    std::size_t boxes = 0;
    double agree = -1;  ///< fraction of pixels equal to the first mode's (compareDepths)
};

/// A peer's preparation: what building its acceleration structure cost.
struct PeerSummary {
    std::string name;
    double buildSeconds = 0;
    double embreeMiB = 0;
    double rssMiB = 0;  ///< process resident memory with the peer's scene built
    std::string note;   ///< why it did not run, when it did not
};

double physicalMemoryGiB() {
    std::ifstream in("/proc/meminfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("MemTotal:", 0) == 0) return std::stod(line.substr(9)) / (1024.0 * 1024.0);
    return 0;
}

/// Per-pixel distances (+inf sky) of every camera, from the first terracast mode.
using ReferenceDistances = std::vector<std::vector<float>>;

std::vector<std::string> splitList(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream list(text);
    for (std::string m; std::getline(list, m, ',');)
        if (!m.empty()) out.push_back(m);
    return out;
}

#ifdef TERRACAST_HAVE_EMBREE
/// Builds each requested Embree scene in turn, casts every camera with both
/// queries, and appends rows; one scene is alive at a time.
/// `pairedStart[c]`: raster+pyramid's start distances for camera c (empty: no pairs).
void runEmbreePeers(const BenchOptions& o, const Terrain& terrain,
                    const std::vector<NamedCamera>& cameras, const ReferenceDistances& reference,
                    const std::vector<std::vector<float>>& pairedStart, std::vector<Row>& rows,
                    std::vector<PeerSummary>& summaries) {
    const double budgetGiB = o.peerMemoryGiB > 0 ? o.peerMemoryGiB : 0.6 * physicalMemoryGiB();
    for (const std::string& peer : splitList(o.peers)) {
        if (peer == "none") continue;
        bench::EmbreeGeometry geometry;
        if (peer == "embree-grid")
            geometry = bench::EmbreeGeometry::Grid;
        else if (peer == "embree-triangles")
            geometry = bench::EmbreeGeometry::Triangles;
        else
            throw UserError{"--peers: unknown peer '" + peer +
                            "' (embree-grid, embree-triangles or none)"};
        PeerSummary summary;
        summary.name = "embree " + std::string(bench::toString(geometry));
        const double needGiB = bench::estimatedEmbreeBytes(terrain, geometry) / double(1 << 30);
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
        auto scene = bench::EmbreeScene::build(terrain, geometry);
        if (!scene) {
            summary.note = scene.error();
            summaries.push_back(summary);
            continue;
        }
        summary.buildSeconds = scene.value()->buildSeconds();
        summary.embreeMiB = scene.value()->embreeBytes() / double(1 << 20);
        summary.rssMiB = memoryMiB().first;
        summaries.push_back(summary);
        for (std::size_t c = 0; c < cameras.size(); ++c) {
            double gridMs = 0;
            for (const Row& r : rows)
                if (r.camera == cameras[c].name && r.mode == "grid") gridMs = r.frameMs;
            for (auto query : {bench::EmbreeQuery::Single, bench::EmbreeQuery::Packet8}) {
                std::vector<double> ms, ratios;
                std::vector<float> distances;
                CastOptions paired;
                paired.startDistance = pairedStart[c];
                for (int k = 0; k <= o.frames; ++k) {  // frame 0 warms up
                    const auto start = std::chrono::steady_clock::now();
                    distances = scene.value()->castFrame(cameras[c].camera, query);
                    const double t = std::chrono::duration<double, std::milli>(
                                         std::chrono::steady_clock::now() - start)
                                         .count();
                    if (k == 0) continue;
                    ms.push_back(t);
                    if (pairedStart[c].empty()) continue;
                    CastStats stats;
                    castFrame(terrain, cameras[c].camera, paired, &stats);
                    ratios.push_back(t / stats.castMs);
                }
                Row r;
                r.earth = "flat";
                r.camera = cameras[c].name;
                r.mode = summary.name + " " + bench::toString(query);
                r.frameMs = r.castMs = r.castAloneMs = median(ms);
                if (!ratios.empty()) r.pairedSpeedup = median(ratios);
                r.mrays = double(distances.size()) / (r.castMs * 1e3);
                r.speedup = gridMs > 0 ? gridMs / r.frameMs : 0.0;
                if (!reference.empty()) r.agree = compareDepths(reference[c], distances).fraction();
                rows.push_back(r);
            }
        }
    }
}
#endif

/// Writes DIR/<camera>.json (cache path, grid frame, camera) and, when `start` is
/// not empty, DIR/<camera>.start.f32 (the start distances, row-major float32): what
/// terracast_castcost needs to replay the frame's cast without GDAL or GL.
void dumpFrame(const std::string& dir, const std::string& cachePath, const Terrain& terrain,
               const NamedCamera& cam, std::span<const float> start) {
    const Camera& c = cam.camera;
    const GridFrame& f = terrain.frame;
    auto v3 = [](const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); };
    nlohmann::json j;
    j["cache"] = cachePath;
    j["frame"] = {
        {"xy_from_grid",
         {f.xyFromGrid[0][0], f.xyFromGrid[0][1], f.xyFromGrid[1][0], f.xyFromGrid[1][1]}},
        {"xy_offset", {f.xyOffset.x, f.xyOffset.y}},
        {"exaggeration", f.exaggeration}};
    j["camera"] = {{"position", v3(c.position)}, {"forward", v3(c.forward)},
                   {"right", v3(c.right)},       {"up", v3(c.up)},
                   {"fov_y_deg", c.fovYDeg},     {"width", c.width},
                   {"height", c.height}};
    const std::string base = dir + "/" + cam.name;
    io::OutputSet outputs;
    auto check = [](Status ok) {
        if (!ok) throw UserError{ok.error()};
    };
    check(io::stageTextFile(outputs, base + ".json", j.dump(2) + "\n", "the frame dump"));
    if (!start.empty())
        check(io::stageTextFile(
            outputs, base + ".start.f32",
            std::string(reinterpret_cast<const char*>(start.data()), start.size() * sizeof(float)),
            "the start distances"));
    check(outputs.commit());
}

/// One Earth model's part of the bench: its terrain, cameras, and every mode's rows.
struct ModelRun {
    std::string earth;
    Terrain terrain;
    std::vector<NamedCamera> cameras;
    ReferenceDistances reference;
    std::vector<std::vector<float>> pairedStart;  ///< raster+pyramid's starts per camera
};

ModelRun runModel(const BenchOptions& o, const io::Dataset& ds, const EarthModel& earth,
                  const std::vector<TraversalMode>& modes, const gpu::BoxChoice& boxes, int w,
                  int h, std::vector<Row>& rows, std::string& gpuSummary) {
    ViewOptions view;
    view.exaggeration = o.exaggeration;
    view.earth.earth = earth.round ? "round" : "flat";
    view.earth.refraction = earth.refraction;
    ModelRun run;
    run.terrain = view.terrain(ds);
    run.earth = run.terrain.round() ? "round" : "flat";
    const Terrain& terrain = run.terrain;
    const World world = ds.world(terrain);
    run.cameras = benchCameras(ds, terrain, world, w, h);
    const auto& cameras = run.cameras;
    auto& reference = run.reference;
    auto& pairedStart = run.pairedStart;
    pairedStart.resize(cameras.size());
    for (std::size_t c = 0; c < cameras.size(); ++c) {
        const NamedCamera& cam = cameras[c];
        double gridMs = 0;
        bool firstMode = true;
        for (TraversalMode requested : modes) {
            FrameLoop loop = openFrameLoop(terrain, requested, boxes);
            if (loop.mode() != requested) continue;  // no GL: the fallback row would repeat
            if (!loop.gpuSummary().empty()) gpuSummary = loop.gpuSummary();
            std::vector<Camera> path(std::size_t(o.frames) + 1, cam.camera);  // +1 warm-up
            std::vector<double> frame, gpu, cast, cells, cellsPixel, nodes, sky;
            std::size_t boxesDrawn = 0;
            double agree = -1;
            std::vector<float> lastStart;  // the last frame's start distances (raster modes)
            auto last = std::chrono::steady_clock::now();
            orUserError(loop.run(path, [&](std::size_t k, const Camera&, const HitBuffer& hits,
                                           const FrameStats& s) {
                const auto now = std::chrono::steady_clock::now();
                const double wall = std::chrono::duration<double, std::milli>(now - last).count();
                last = now;
                if (k == 0) {  // warm-up: page faults, first GL compile
                    // castcost replays the flat Earth's grid rays.
                    if (!o.dumpDir.empty() && !terrain.round() &&
                        (requested == TraversalMode::RasterPyramid || firstMode))
                        dumpFrame(o.dumpDir, ds.info().cachePath, terrain, cam,
                                  requested == TraversalMode::RasterPyramid
                                      ? s.startDistance
                                      : std::span<const float>{});
                    if (firstMode)
                        reference.push_back(hits.distance());
                    else
                        agree = compareDepths(reference.back(), hits.distance()).fraction();
                    return;
                }
                frame.push_back(wall);
                gpu.push_back(s.gpuMs);
                cast.push_back(s.castMs);
                cells.push_back(s.cellsPerRay());
                const auto& t = s.cast.traversal;
                cellsPixel.push_back(double(t.cellsVisited) / (double(w) * double(h)));
                nodes.push_back(t.rays ? double(t.nodesVisited) / double(t.rays) : 0.0);
                sky.push_back(100.0 * s.skyFraction());
                boxesDrawn = s.boxes;
                if (k == std::size_t(o.frames))  // the last frame, outside its timing
                    lastStart.assign(s.startDistance.begin(), s.startDistance.end());
            }));
            Row r;
            r.earth = run.earth;
            r.camera = cam.name;
            r.mode = toString(requested);
            r.frameMs = median(frame);
            r.gpuMs = mean(gpu);
            r.castMs = r.castAloneMs = median(cast);
            if (!lastStart.empty()) {
                CastOptions alone;
                alone.traversal = cpuWalk(loop.mode());
                alone.startDistance = lastStart;
                std::vector<double> ms;
                for (int k = 0; k < o.frames; ++k) {
                    CastStats stats;
                    castFrame(terrain, cam.camera, alone, &stats);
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

void run(const BenchOptions& o) {
    if (o.frames < 1 || o.frames > 1000) throw UserError{"--frames must be in 1..1000"};
    ViewOptions view;
    view.size = o.size;
    const auto [w, h] = view.imageSize();
    std::vector<TraversalMode> modes;
    for (const std::string& m : splitList(o.modes)) modes.push_back(parseMode(m));
    const gpu::BoxChoice boxes = parseBoxes(o.boxes);
    std::vector<EarthModel> earths;
    for (const std::string& e : splitList(o.earth)) {
        EarthOptions options;
        options.earth = e;
        options.refraction = o.refraction;
        earths.push_back(options.model());
    }
    if (earths.empty()) throw UserError{"--earth: give round, flat or round,flat"};

    const io::Dataset ds = o.dataset.open();
    std::vector<Row> rows;
    std::string gpuSummary;
    std::vector<ModelRun> runs;
    for (const EarthModel& earth : earths)
        runs.push_back(runModel(o, ds, earth, modes, boxes, w, h, rows, gpuSummary));
    // The peers build their scenes in the flat map frame: they run beside the flat
    // Earth's rows, on its cameras.
    const ModelRun* flat = nullptr;
    for (const ModelRun& r : runs)
        if (r.earth == "flat") flat = &r;
    const auto& cameras = runs.front().cameras;
    const auto [rss, peak] = memoryMiB();
    std::vector<PeerSummary> peers;
#ifdef TERRACAST_HAVE_EMBREE
    if (flat)
        runEmbreePeers(o, flat->terrain, flat->cameras, flat->reference, flat->pairedStart, rows,
                       peers);
    else if (o.peers != "none")
        peers.push_back(
            {"embree", 0, 0, 0, "not run: the peers cast the flat Earth (--earth flat)"});
#else
    if (o.peers != "none")
        peers.push_back({"embree", 0, 0, 0, "not built: install libembree-dev and reconfigure"});
#endif
    const double peakAll = memoryMiB().second;
    std::stable_sort(rows.begin(), rows.end(), [&](const Row& a, const Row& b) {
        auto rank = [&](const std::string& name) {
            for (std::size_t c = 0; c < cameras.size(); ++c)
                if (cameras[c].name == name) return c;
            return cameras.size();
        };
        return rank(a.camera) < rank(b.camera);
    });
    const io::DatasetInfo& info = ds.info();
    if (o.json) {
        nlohmann::json j;
        j["dataset"] = info.sources;
        j["size"] = {info.width, info.height};
        j["image"] = {w, h};
        j["frames"] = o.frames;
        j["gpu"] = gpuSummary;
        j["prepare_seconds"] = info.prepareSeconds;
        j["rss_mib"] = rss;
        j["peak_rss_mib"] = peak;
        j["peak_rss_with_peers_mib"] = peakAll;
        for (const PeerSummary& p : peers)
            j["peers"].push_back({{"name", p.name},
                                  {"build_seconds", p.buildSeconds},
                                  {"embree_mib", p.embreeMiB},
                                  {"rss_mib", p.rssMiB},
                                  {"note", p.note}});
        for (const Row& r : rows)
            j["rows"].push_back({{"earth", r.earth},
                                 {"camera", r.camera},
                                 {"mode", r.mode},
                                 {"frame_ms", r.frameMs},
                                 {"gpu_ms", r.gpuMs},
                                 {"cast_ms", r.castMs},
                                 {"cast_alone_ms", r.castAloneMs},
                                 {"paired_speedup", r.pairedSpeedup},
                                 {"mrays_per_s", r.mrays},
                                 {"cells_per_ray", r.cellsPerRay},
                                 {"nodes_per_ray", r.nodesPerRay},
                                 {"sky_skipped_percent", r.skyPercent},
                                 {"boxes", r.boxes},
                                 {"speedup_vs_grid", r.speedup},
                                 {"agree", r.agree}});
        std::printf("%s\n", j.dump(2).c_str());
        return;
    }
    std::printf("dataset: %s%s, %d x %d samples; image %dx%d; median of %d frames\n",
                info.sources.front().c_str(), info.sources.size() > 1 ? " (+more)" : "", info.width,
                info.height, w, h, o.frames);
    std::printf("prepare %.3f s (%s), memory %.0f MiB resident, %.0f MiB peak%s%s\n",
                info.prepareSeconds, info.cacheHit ? "cache mapped" : "built", rss, peak,
                gpuSummary.empty() ? "" : "; gpu: ", gpuSummary.c_str());
    for (const PeerSummary& p : peers) {
        if (!p.note.empty())
            std::printf("%s: %s\n", p.name.c_str(), p.note.c_str());
        else
            std::printf(
                "%s: build %.2f s, %.0f MiB allocated by Embree, %.0f MiB resident with "
                "it\n",
                p.name.c_str(), p.buildSeconds, p.embreeMiB, p.rssMiB);
    }
    if (!peers.empty()) std::printf("peak resident memory with peers: %.0f MiB\n", peakAll);
    std::printf(
        "| earth | camera | mode | frame ms | GPU pass ms | CPU cast ms | CPU cast alone ms | "
        "Mrays/s | cells/ray | cells/pixel | nodes/ray | sky skipped | boxes | speedup vs grid | "
        "agree | raster+pyramid faster, paired |\n");
    std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& r : rows) {
        char speedup[32] = "-", agree[32] = "-";
        if (r.speedup > 0) std::snprintf(speedup, sizeof speedup, "%.2fx", r.speedup);
        if (r.agree >= 0) std::snprintf(agree, sizeof agree, "%.3f %%", 100.0 * r.agree);
        char paired[32] = "-";
        if (r.pairedSpeedup > 0) std::snprintf(paired, sizeof paired, "%.2fx", r.pairedSpeedup);
        const bool peer = r.mode.rfind("embree", 0) == 0;
        if (peer)
            std::printf(
                "| %s | %s | %s | %.1f | - | %.1f | %.1f | %.2f | - | - | - | - | - | %s | %s | %s "
                "|\n",
                r.earth.c_str(), r.camera.c_str(), r.mode.c_str(), r.frameMs, r.castMs,
                r.castAloneMs, r.mrays, speedup, agree, paired);
        else
            std::printf(
                "| %s | %s | %s | %.1f | %.1f | %.1f | %.1f | %.2f | %.2f | %.2f | %.2f | %.1f %% "
                "| "
                "%zu | %s | %s | - |\n",
                r.earth.c_str(), r.camera.c_str(), r.mode.c_str(), r.frameMs, r.gpuMs, r.castMs,
                r.castAloneMs, r.mrays, r.cellsPerRay, r.cellsPerPixel, r.nodesPerRay, r.skyPercent,
                r.boxes, speedup, agree);
    }
    std::printf(
        "agree: pixels whose hit/sky class and distance (within 1e-4 relative) equal "
        "the first mode's; CPU cast alone: the raster modes' start distances cast again "
        "with no GPU pass (here llvmpipe, on the same cores) running beside the cast;\n"
        "raster+pyramid faster, paired: median over frames of the peer's frame ms over "
        "raster+pyramid's cast alone timed right after it\n");
    // The round Earth's cost: its rows against the flat Earth's, camera by camera.
    bool header = false;
    for (const Row& r : rows) {
        if (r.earth != "round" || r.mode.rfind("embree", 0) == 0) continue;
        for (const Row& f : rows) {
            if (f.earth != "flat" || f.camera != r.camera || f.mode != r.mode) continue;
            if (!header) {
                std::printf(
                    "\n| camera | mode | round / flat, CPU cast alone | round / flat, frame "
                    "| cells/ray round, flat |\n|---|---|---:|---:|---:|\n");
                header = true;
            }
            std::printf("| %s | %s | %.3f | %.3f | %.2f, %.2f |\n", r.camera.c_str(),
                        r.mode.c_str(), r.castAloneMs / f.castAloneMs, r.frameMs / f.frameMs,
                        r.cellsPerRay, f.cellsPerRay);
        }
    }
}

}  // namespace

void addBenchCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("bench", "time every traversal mode on fixed cameras");
    auto o = std::make_shared<BenchOptions>();
    o->dataset.add(*cmd);
    cmd->add_option("--size", o->size, "image size WxH")->capture_default_str();
    cmd->add_option("--frames", o->frames, "frames per camera and mode (median)")
        ->capture_default_str();
    cmd->add_option("--modes", o->modes, "comma-separated traversal modes")->capture_default_str();
    cmd->add_option("--boxes", o->boxes, "GPU pass: pyramid level of the boxes, or auto")
        ->capture_default_str();
    cmd->add_option("--exaggeration", o->exaggeration, "vertical exaggeration")
        ->capture_default_str();
    cmd->add_option("--earth", o->earth,
                    "Earth models timed side by side: round, flat or round,flat (the peers run "
                    "beside the flat Earth)")
        ->capture_default_str();
    cmd->add_option("--refraction", o->refraction, "refraction coefficient of the round Earth")
        ->capture_default_str();
    cmd->add_option("--peers", o->peers,
                    "peers cast on the same cameras: embree-grid, embree-triangles, none")
        ->capture_default_str();
    cmd->add_option("--peer-memory", o->peerMemoryGiB,
                    "GiB a peer's scene may take (default 60 % of physical memory)");
    cmd->add_flag("--json", o->json, "print JSON");
    cmd->add_option("--dump-frames", o->dumpDir,
                    "write each camera (and raster+pyramid's start distances) to DIR for "
                    "terracast_castcost");
    cmd->callback([o] { run(*o); });
}

}  // namespace terracast::app
