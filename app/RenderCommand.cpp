#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <terracast/core/Picking.h>
#include <terracast/core/Shading.h>
#include <terracast/io/ImageOutput.h>
#include <terracast/io/Kml.h>
#include <terracast/io/StagedFile.h>
#include <terracast/io/ViewExport.h>

#include "Commands.h"
#include "Options.h"
#include "ViewAnnotations.h"

namespace terracast::app {

namespace {

struct RenderOptions {
    DatasetOptions dataset;
    ViewOptions view;
    ImageryFlags imagery;
    std::string output;
    std::string depth;
    std::string traversal = "raster+pyramid";
    std::string boxes = "auto";
    std::string path;
    ShadingFlags shading;
    int samples = 1;  ///< rays per pixel for the colour (a square number)
    HazeOption haze;
    bool stats = false;
    bool georef = false;  ///< also <output>.georef.tif and <output>.camera.json
    std::string kml;      ///< a KML PhotoOverlay of the view
    CameraFileOption cameraFile;
    AnnotationOptions annotations;  ///< --viewshed-from, --labels, --peaks, --labels-out
};

/// "frame_%04d.png" with index k; the pattern must hold exactly one integer field.
std::string framePath(const std::string& pattern, std::size_t k) {
    char buf[4096];
    std::snprintf(buf, sizeof buf, pattern.c_str(), int(k));
    return buf;
}

void checkFramePattern(const std::string& pattern) {
    const auto p = pattern.find('%');
    const bool ok = p != std::string::npos && pattern.find('%', p + 1) == std::string::npos &&
                    pattern.find_first_of("d", p) != std::string::npos &&
                    pattern.find_first_not_of("0123456789", p + 1) == pattern.find('d', p);
    if (!ok)
        throw UserError{
            "-o '" + pattern +
            "': with --path the output needs one frame number field, e.g. frame_%04d.png"};
}

void printFrameStats(std::size_t k, const FrameStats& s, double shadeMs) {
    std::fprintf(
        stderr,
        "frame %zu: gpu %.2f ms, readback %.2f ms, wait %.2f ms, cast %.2f ms, shade+write "
        "%.2f ms, frame %.2f ms; boxes %zu, sky skipped %.1f %%, cells/ray %.2f, "
        "nodes/ray %.2f, segments/ray %.2f\n",
        k, s.gpuMs, s.readbackMs, s.waitMs, s.castMs, shadeMs, s.frameMs, s.boxes,
        100.0 * s.skyFraction(), s.cellsPerRay(),
        s.cast.traversal.rays
            ? double(s.cast.traversal.nodesVisited) / double(s.cast.traversal.rays)
            : 0.0,
        s.cast.traversal.rays ? double(s.cast.traversal.segments) / double(s.cast.traversal.rays)
                              : 0.0);
}

namespace fs = std::filesystem;

/// One stderr line per frame of a --path: "frame 3/120 frame_0002.png, 0.41 s/frame,
/// ETA 48 s" (the mean so far times the frames left).
void reportPathProgress(std::size_t k, std::size_t frames,
                        std::chrono::steady_clock::time_point start, const std::string& out) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double perFrame = elapsed / double(k + 1);
    const double eta = perFrame * double(frames - k - 1);
    char left[64];
    if (eta < 60.0)
        std::snprintf(left, sizeof left, "%.0f s", eta);
    else if (eta < 3600.0)
        std::snprintf(left, sizeof left, "%d min %02d s", int(eta) / 60, int(eta) % 60);
    else
        std::snprintf(left, sizeof left, "%d h %02d min", int(eta) / 3600, int(eta) / 60 % 60);
    std::fprintf(stderr, "terracast: frame %zu/%zu %s, %.2f s/frame, ETA %s\n", k + 1, frames,
                 out.c_str(), perFrame, k + 1 == frames ? "done" : left);
}

/// `path` can be created (checked before any work): see io::checkWritableTarget.
void checkWritableBeside(const std::string& path, const std::string& what) {
    if (auto ok = io::checkWritableTarget(path); !ok)
        throw UserError{ok.error() + " (" + what + ")"};
}

/// --georef and --kml outputs of a single view, staged with the image.
void stageGeoreferencedOutputs(io::OutputSet& outputs, const RenderOptions& o,
                               const io::Dataset& dataset, const Terrain& terrain,
                               const Camera& camera, const GeodeticPose& pose,
                               const HitBuffer& hits) {
    const io::CameraRecord record = io::viewRecord(dataset, terrain, pose, camera, o.output);
    if (o.georef)
        orUserError(io::stageViewGeoref(outputs, o.output, dataset, terrain, pose, camera, hits));
    if (!o.kml.empty()) {
        io::PhotoOverlay overlay;
        overlay.name = record.image;
        std::error_code ec;
        const fs::path kmlDir = fs::absolute(fs::path(o.kml), ec).parent_path();
        const fs::path rel = fs::absolute(o.output, ec).lexically_relative(kmlDir);
        overlay.imageHref = rel.empty() ? fs::absolute(o.output, ec).string() : rel.string();
        overlay.pose = pose;
        overlay.fovYDeg = camera.fovYDeg;
        overlay.width = camera.width;
        overlay.height = camera.height;
        // Google Earth draws the photo this far along the view: the centre's distance.
        const auto centre = pickImagePoint(terrain, dataset.world(terrain), camera,
                                           0.5 * camera.width, 0.5 * camera.height);
        if (centre) overlay.nearMeters = std::max(1.0, centre->distanceMeters);
        if (auto ok = io::stagePhotoOverlayKml(outputs, o.kml, overlay); !ok)
            throw UserError{ok.error()};
    }
}

void run(const RenderOptions& o, const std::optional<CameraSpec>& fileSpec) {
    const TraversalMode mode = parseMode(o.traversal);
    const gpu::BoxChoice boxes = parseBoxes(o.boxes);
    o.shading.validate();
    o.haze.validate();
    if (!validSampleCount(o.samples))
        throw UserError{"--samples " + std::to_string(o.samples) +
                        ": expected a square number of rays per pixel, 1 to " +
                        std::to_string(kMaxSamples) + " (1, 4, 9, 16, ...)"};
    if (!o.path.empty()) checkFramePattern(o.output);
    const std::string firstOutput = o.path.empty() ? o.output : framePath(o.output, 0);
    if (auto ok = io::checkImagePath(firstOutput); !ok) throw UserError{ok.error()};
    if (!o.depth.empty()) {
        if (!o.path.empty())
            throw UserError{"--depth writes one view; it does not combine with --path"};
        if (auto ok = io::checkImagePath(o.depth); !ok) throw UserError{ok.error()};
    }
    if (!o.path.empty() && (o.georef || !o.kml.empty() || fileSpec))
        throw UserError{"--georef, --kml and --camera-file are for one view; not with --path"};
    if (!o.kml.empty()) checkWritableBeside(o.kml, "--kml");
    if (!o.annotations.labelsOut.empty()) {
        if (!o.path.empty()) throw UserError{"--labels-out lists one view; not with --path"};
        checkWritableBeside(o.annotations.labelsOut, "--labels-out");
    }

    const io::Dataset dataset = o.dataset.open();
    const io::DatasetInfo& info = dataset.info();
    const auto [width, height] = o.view.imageSize();
    const Terrain terrain = o.view.terrain(dataset);
    const World world = dataset.world(terrain);
    std::vector<Camera> cameras;
    std::optional<GeodeticPose> viewPose;  ///< the exact pose of a single view
    if (o.path.empty()) {
        const CameraSpec spec = fileSpec ? *fileSpec : o.view.spec();
        viewPose = resolvePose(dataset, terrain, world, spec, width, height);
        cameras.push_back(cameraFromPose(world, *viewPose, spec.fovDeg, width, height));
    } else {
        const auto specs = orUserError(io::readCameraPath(o.path, o.view.fovDeg));
        for (std::size_t k = 0; k < specs.size(); ++k) {
            try {
                cameras.push_back(resolveCamera(dataset, terrain, world, specs[k], width, height));
            } catch (const UserError& e) {
                throw UserError{o.path + ": camera " + std::to_string(k) + ": " + e.message};
            }
        }
    }
    std::optional<ViewAnnotations> annotations;
    if (o.annotations.any() || !o.annotations.labelsOut.empty())
        annotations.emplace(o.annotations, dataset, terrain, world);
    const io::DrapedImagery imagery = o.imagery.load(dataset);
    if (o.stats) printImageryStats(imagery);
    // The ramp file is read once, not per frame of a path.
    const ShadingOptions baseShading =
        perspectiveShading(o.shading, o.imagery, imagery, dataset, o.haze);
    FrameLoop loop = openFrameLoop(terrain, mode, boxes);
    if (o.stats && !loop.gpuSummary().empty())
        std::fprintf(stderr, "gpu: %s\n", loop.gpuSummary().c_str());

    double sumGpu = 0, sumCast = 0, sumShade = 0, sumWait = 0;
    const auto wallStart = std::chrono::steady_clock::now();
    orUserError(loop.run(cameras, [&](std::size_t k, const Camera& camera, const HitBuffer& hits,
                                      const FrameStats& stats) {
        const auto shadeStart = std::chrono::steady_clock::now();
        ShadingOptions shading = baseShading;
        orientShading(shading, world, camera);
        // The sub-pixel rays colour the image; `hits`, the centre rays, stay what
        // --depth, --georef and the annotations report. They walk the pyramid from the
        // camera (no GPU starts: castFrameSample), or the grid for --traversal grid.
        const Traversal sampleWalk =
            loop.mode() == TraversalMode::Grid ? Traversal::Grid : Traversal::Pyramid;
        RgbImage image = shadeFrameSampled(terrain, camera, hits, shading, o.samples, sampleWalk);
        const GeodeticPose pose = viewPose ? *viewPose : poseFromCamera(world, camera);
        const std::string out = o.path.empty() ? o.output : framePath(o.output, k);
        // Every output of the view is written and checked, then all are put in place
        // together (or none: the files there before stay as they were).
        io::OutputSet outputs;
        if (annotations) annotations->apply(image, camera, hits, &outputs);
        orUserError(io::stageViewImage(outputs, out, dataset, terrain, pose, camera, image,
                                       toString(loop.mode())));
        if (viewPose && (o.georef || !o.kml.empty()))
            stageGeoreferencedOutputs(outputs, o, dataset, terrain, camera, pose, hits);
        if (!o.depth.empty())
            if (auto ok = io::stageFloatImage(outputs, o.depth, hits.width, hits.height,
                                              hits.distance(), "Z");
                !ok)
                throw UserError{ok.error()};
        orUserError(io::commitView(outputs));
        const double shadeMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - shadeStart)
                .count();
        sumGpu += stats.gpuMs;
        sumCast += stats.castMs;
        sumShade += shadeMs;
        sumWait += stats.waitMs;
        if (o.stats) {
            if (k == 0)
                std::fprintf(stderr, "camera %s fov %.2f size %dx%d traversal %s, prepare %.3f s\n",
                             poseString(pose).c_str(), camera.fovYDeg, camera.width, camera.height,
                             toString(loop.mode()), info.prepareSeconds);
            printFrameStats(k, stats, shadeMs);
        }
        std::printf("%s\n", out.c_str());
        if (!o.path.empty()) reportPathProgress(k, cameras.size(), wallStart, out);
    }));
    if (o.stats && cameras.size() > 1) {
        const double wall =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wallStart)
                .count();
        const double n = double(cameras.size());
        // Pipelined, the CPU waits only for what the GPU pass did not hide behind the
        // previous frame's cast and shading: frame ≈ max(GPU, CPU), not their sum.
        std::fprintf(stderr,
                     "%zu frames in %.1f ms: %.2f ms/frame; per frame: GPU pass %.2f ms, CPU cast "
                     "%.2f ms + shade/write %.2f ms, CPU waited for the GPU %.2f ms "
                     "(serial would be %.2f ms)\n",
                     cameras.size(), wall, wall / n, sumGpu / n, sumCast / n, sumShade / n,
                     sumWait / n, (sumGpu + sumCast + sumShade) / n);
    }
}

}  // namespace

void addRenderCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("render", "ray cast a view of the dataset to an image");
    auto o = std::make_shared<RenderOptions>();
    o->dataset.add(*cmd);
    o->view.add(*cmd);
    o->imagery.add(*cmd);
    cmd->add_option("-o,--output", o->output, "image file (.png, .jpg, .tif, .exr)")->required();
    cmd->add_option("--depth", o->depth,
                    "also write the ray distance per pixel (e.g. depth.exr; sky = +inf)");
    cmd->add_option("--traversal", o->traversal,
                    "grid | pyramid | raster | raster+pyramid (raster: GPU start points)")
        ->capture_default_str();
    cmd->add_option("--boxes", o->boxes, "GPU pass: pyramid level of the boxes, or auto")
        ->capture_default_str();
    cmd->add_option("--path", o->path, "camera path JSON: render every camera (-o frame_%04d.png)");
    o->shading.add(*cmd);
    cmd->add_option("--samples", o->samples,
                    "rays per pixel for the colour, a square number (4: 2x2 stratified jitter); "
                    "--depth and --georef keep the centre ray")
        ->capture_default_str();
    o->annotations.add(*cmd);
    o->haze.add(*cmd);
    cmd->add_flag("--stats", o->stats, "print timings and traversal counters");
    cmd->add_flag("--georef", o->georef,
                  "also write OUTPUT.georef.tif (per pixel: longitude, latitude, elevation, "
                  "distance; Float64, NaN for sky) and OUTPUT.camera.json");
    cmd->add_option("--kml", o->kml, "also write a KML PhotoOverlay of the view (Google Earth)");
    o->cameraFile.add(*cmd);
    cmd->callback([o, cmd] {
        RenderOptions options = *o;
        const auto fileSpec = options.cameraFile.apply(*cmd, options.view);
        run(options, fileSpec);
    });
}

}  // namespace terracast::app
