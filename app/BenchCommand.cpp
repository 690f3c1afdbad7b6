// terracast bench: fixed cameras × every traversal mode, one table (DESIGN.md,
// "Performance is measured, not asserted").
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "Commands.h"
#include "FrameLoop.h"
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
    bool json = false;
};

struct NamedCamera {
    std::string name;
    Camera camera;
};

/// The fixed camera set: the whole dataset, an oblique low view with the horizon,
/// and a nadir close-up, all derived from the dataset's own extent.
std::vector<NamedCamera> benchCameras(const io::Dataset& ds, double exaggeration, int w, int h) {
    const io::DatasetInfo& info = ds.info();
    const GridFrame frame = ds.gridFrame(exaggeration);
    const double cw = ds.heights().width() - 1, ch = ds.heights().height() - 1;
    auto lonLatAt = [&](double fx, double fy) {
        return ds.geo().lonLatHeightFromWorld(frame.worldFromGrid({fx * cw, fy * ch, 0.0}));
    };
    auto groundAt = [&](const glm::dvec3& llh) {
        return ds.heightAt(llh.x, llh.y).value_or(info.maxHeight);
    };
    std::vector<NamedCamera> cams;
    cams.push_back({"overview", resolveCamera(ds, CameraSpec{}, exaggeration, w, h)});

    // Oblique: from the southern edge (grid rows run south), looking north, low.
    const glm::dvec3 south = lonLatAt(0.5, 0.92);
    const double span = std::max(info.maxHeight - info.minHeight, 1.0);
    CameraSpec oblique;
    oblique.pose = GeodeticPose{
        south.y, south.x, std::max(groundAt(south), info.minHeight) + 0.15 * span, 0.0, -6.0, 0.0};
    cams.push_back({"oblique", resolveCamera(ds, oblique, exaggeration, w, h)});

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
    cams.push_back({"nadir", resolveCamera(ds, nadir, exaggeration, w, h)});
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
    std::string camera, mode;
    double frameMs = 0, gpuMs = 0, castMs = 0, mrays = 0, cellsPerRay = 0, cellsPerPixel = 0,
           nodesPerRay = 0, skyPercent = 0, speedup = 0;
    std::size_t boxes = 0;
};

void run(const BenchOptions& o) {
    if (o.frames < 1 || o.frames > 1000) throw UserError{"--frames must be in 1..1000"};
    ViewOptions view;
    view.size = o.size;
    view.exaggeration = o.exaggeration;
    const auto [w, h] = view.imageSize();
    std::vector<Mode> modes;
    std::stringstream list(o.modes);
    for (std::string m; std::getline(list, m, ',');) modes.push_back(parseMode(m));
    const BoxChoice boxes = parseBoxes(o.boxes);

    const io::Dataset ds = o.dataset.open();
    const Terrain terrain = ds.terrain(o.exaggeration);
    const auto cameras = benchCameras(ds, o.exaggeration, w, h);
    std::vector<Row> rows;
    std::string gpuSummary;
    for (const NamedCamera& cam : cameras) {
        double gridMs = 0;
        for (Mode requested : modes) {
            FrameLoop loop(terrain, requested, boxes);
            if (loop.mode() != requested) continue;  // no GL: the fallback row would repeat
            if (!loop.gpuSummary().empty()) gpuSummary = loop.gpuSummary();
            std::vector<Camera> path(std::size_t(o.frames) + 1, cam.camera);  // +1 warm-up
            std::vector<double> frame, gpu, cast, cells, cellsPixel, nodes, sky;
            std::size_t boxesDrawn = 0;
            auto last = std::chrono::steady_clock::now();
            loop.run(path, [&](std::size_t k, const Camera&, const HitBuffer&,
                               const FrameStats& s) {
                const auto now = std::chrono::steady_clock::now();
                const double wall = std::chrono::duration<double, std::milli>(now - last).count();
                last = now;
                if (k == 0) return;  // warm-up: page faults, first GL compile
                frame.push_back(wall);
                gpu.push_back(s.gpuMs);
                cast.push_back(s.castMs);
                cells.push_back(s.cellsPerRay());
                const auto& t = s.cast.traversal;
                cellsPixel.push_back(double(t.cellsVisited) / (double(w) * double(h)));
                nodes.push_back(t.rays ? double(t.nodesVisited) / double(t.rays) : 0.0);
                sky.push_back(100.0 * s.skyFraction());
                boxesDrawn = s.boxes;
            });
            Row r;
            r.camera = cam.name;
            r.mode = toString(requested);
            r.frameMs = median(frame);
            r.gpuMs = mean(gpu);
            r.castMs = median(cast);
            r.mrays = double(w) * double(h) / (r.castMs * 1e3);
            r.cellsPerRay = mean(cells);
            r.cellsPerPixel = mean(cellsPixel);
            r.nodesPerRay = mean(nodes);
            r.skyPercent = mean(sky);
            r.boxes = boxesDrawn;
            if (requested == Mode::Grid) gridMs = r.frameMs;
            r.speedup = gridMs > 0 ? gridMs / r.frameMs : 0.0;
            rows.push_back(r);
        }
    }
    const auto [rss, peak] = memoryMiB();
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
        for (const Row& r : rows)
            j["rows"].push_back({{"camera", r.camera},
                                 {"mode", r.mode},
                                 {"frame_ms", r.frameMs},
                                 {"gpu_ms", r.gpuMs},
                                 {"cast_ms", r.castMs},
                                 {"mrays_per_s", r.mrays},
                                 {"cells_per_ray", r.cellsPerRay},
                                 {"nodes_per_ray", r.nodesPerRay},
                                 {"sky_skipped_percent", r.skyPercent},
                                 {"boxes", r.boxes},
                                 {"speedup_vs_grid", r.speedup}});
        std::printf("%s\n", j.dump(2).c_str());
        return;
    }
    std::printf("dataset: %s%s, %d x %d samples; image %dx%d; median of %d frames\n",
                info.sources.front().c_str(), info.sources.size() > 1 ? " (+more)" : "", info.width,
                info.height, w, h, o.frames);
    std::printf("prepare %.3f s (%s), memory %.0f MiB resident, %.0f MiB peak%s%s\n",
                info.prepareSeconds, info.cacheHit ? "cache mapped" : "built", rss, peak,
                gpuSummary.empty() ? "" : "; gpu: ", gpuSummary.c_str());
    std::printf(
        "| camera | mode | frame ms | GPU pass ms | CPU cast ms | Mrays/s | cells/ray | "
        "cells/pixel | nodes/ray | sky skipped | boxes | speedup vs grid |\n");
    std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (const Row& r : rows) {
        char speedup[32] = "-";
        if (r.speedup > 0) std::snprintf(speedup, sizeof speedup, "%.2fx", r.speedup);
        std::printf(
            "| %s | %s | %.1f | %.1f | %.1f | %.2f | %.2f | %.2f | %.2f | %.1f %% | %zu | %s |\n",
            r.camera.c_str(), r.mode.c_str(), r.frameMs, r.gpuMs, r.castMs, r.mrays, r.cellsPerRay,
            r.cellsPerPixel, r.nodesPerRay, r.skyPercent, r.boxes, speedup);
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
    cmd->add_flag("--json", o->json, "print JSON");
    cmd->callback([o] { run(*o); });
}

}  // namespace terracast::app
