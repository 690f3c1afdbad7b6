// terracast bench: fixed cameras × every traversal mode, one table (DESIGN.md,
// "Performance is measured, not asserted"); the harness is bench/BenchRun.h.
#include <algorithm>
#include <cstdio>
#include <iterator>
#include <memory>
#include <sstream>
#include <tuple>

#include <terracast/bench/BenchReport.h>
#include <terracast/bench/BenchRun.h>
#include <terracast/bench/Peer.h>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

/// bench::kBenchCameraNames joined by `separator`.
std::string cameraNames(const char* separator) {
    std::string names;
    for (const char* name : bench::kBenchCameraNames) {
        if (!names.empty()) names += separator;
        names += name;
    }
    return names;
}

struct BenchOptions {
    DatasetOptions dataset;
    std::string size = "1280x720";
    int frames = 5;
    std::string modes = "grid,pyramid,raster,raster+pyramid";
    std::string cameras = cameraNames(",");
    std::string boxes = "auto";
    double exaggeration = 1.0;
    std::string peers = "embree-grid,embree-triangles";
    double peerMemoryGiB = 0;  ///< 0: 60 % of physical memory
    bool json = false;
    std::string dumpDir;  ///< --dump-frames: each camera and its start distances, for castcost
    std::string earth = "round,flat";  ///< the Earth models to time, side by side
    double refraction = 0.13;
};

std::vector<std::string> splitList(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream list(text);
    for (std::string m; std::getline(list, m, ',');)
        if (!m.empty()) out.push_back(m);
    return out;
}

void run(const BenchOptions& o) {
    if (o.frames < 1 || o.frames > 1000) throw UserError{"--frames must be in 1..1000"};
    ViewOptions view;
    view.size = o.size;
    view.exaggeration = o.exaggeration;
    bench::BenchSetup setup;
    std::tie(setup.width, setup.height) = view.imageSize();
    setup.frames = o.frames;
    for (const std::string& m : splitList(o.modes)) setup.modes.push_back(parseMode(m));
    for (const std::string& c : splitList(o.cameras)) {
        if (std::none_of(std::begin(bench::kBenchCameraNames), std::end(bench::kBenchCameraNames),
                         [&](const char* name) { return c == name; }))
            throw UserError{"--cameras: no camera '" + c + "' (" + cameraNames(", ") + ")"};
        setup.cameras.push_back(c);
    }
    if (setup.cameras.empty())
        throw UserError{"--cameras: give one or more of " + cameraNames(", ")};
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
    const io::DatasetInfo& info = ds.info();
    std::vector<bench::BenchModel> models;
    std::vector<World> worlds;
    worlds.reserve(earths.size());
    for (const EarthModel& earth : earths) {
        view.earth.earth = earth.round ? "round" : "flat";
        view.earth.refraction = earth.refraction;
        bench::BenchModel model;
        model.terrain = view.terrain(ds);
        model.earth = model.terrain.round() ? "round" : "flat";
        worlds.push_back(ds.world(model.terrain));
        model.world = &worlds.back();
        model.minHeight = info.minHeight;
        model.maxHeight = info.maxHeight;
        models.push_back(model);
    }
    setup.openLoop = [&boxes](const Terrain& terrain, TraversalMode mode) {
        return openFrameLoop(terrain, mode, boxes);
    };
    // The peers cast the flat Earth (their scenes are in its map frame).
    const Terrain* flat = nullptr;
    for (const bench::BenchModel& m : models)
        if (m.earth == "flat") flat = &m.terrain;
    setup.peers = bench::openPeers(splitList(o.peers), flat ? *flat : models.front().terrain);
    setup.peersAsked = o.peers != "none";
    setup.peerMemoryGiB = o.peerMemoryGiB;
    setup.dumpDir = o.dumpDir;
    setup.cachePath = info.cachePath;

    const bench::BenchResults results = orUserError(bench::runBench(setup, models));
    const bench::BenchDataset dataset{info.sources, info.width, info.height, info.prepareSeconds,
                                      info.cacheHit};
    const std::string report = o.json ? bench::benchJson(dataset, setup, results)
                                      : bench::benchTable(dataset, setup, results);
    std::fputs(report.c_str(), stdout);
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
    cmd->add_option("--cameras", o->cameras, "comma-separated cameras to time")
        ->capture_default_str();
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
