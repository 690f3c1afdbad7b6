// terracast viewshed: what one or more observers see, per sample of the DEM's grid,
// as a GeoTIFF on that grid (issue 14). Exact: every target's sight line is walked
// over the same surface as render's rays (Visibility.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>

#include <terracast/core/Visibility.h>
#include <terracast/io/GridRaster.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/PointLayer.h>
#include <terracast/io/Progress.h>

#include "Commands.h"
#include "Observers.h"
#include "Options.h"

namespace terracast::app {

namespace {

struct ViewshedOptions {
    DatasetOptions dataset;
    EarthOptions earth;
    ObserverOptions observers;
    double targetHeight = 0.0;
    double maxDistance = 0.0;
    std::string mode = "visible";
    std::string output;
};

// The values written per mode, and the nodata value beside them.
constexpr double kVisibleValue = 255, kHiddenValue = 0, kByteNodata = 128;
constexpr double kCountNodata = 65535;

void run(const ViewshedOptions& o) {
    ViewshedMode mode = ViewshedMode::Visible;
    if (o.mode == "min-height")
        mode = ViewshedMode::MinHeight;
    else if (o.mode != "visible" && o.mode != "count")
        throw UserError{"--mode '" + o.mode + "': expected visible, count or min-height"};
    if (!(o.targetHeight >= 0.0 && o.targetHeight < 1e5))
        throw UserError{"--target-height must be a height in metres, 0 or more"};
    if (!(o.maxDistance >= 0.0 && o.maxDistance < 1e8))
        throw UserError{"--max-distance must be a distance in metres, 0 (no limit) or more"};
    const EarthModel earth = o.earth.model();

    const io::Dataset dataset = o.dataset.open();
    const Terrain terrain = dataset.terrain(1.0, earth);
    const World world = dataset.world(terrain);
    const std::vector<Observer> observers = o.observers.resolve(dataset, terrain, world);
    if (observers.size() > 65534 && o.mode == "count")
        throw UserError{"--mode count: at most 65534 observers (the count is a UInt16)"};

    const io::DatasetInfo& info = dataset.info();
    const std::size_t n = std::size_t(info.width) * std::size_t(info.height);
    // visible: seen by any observer; count: by how many; min-height: the least
    // height over the ground at which some observer sees it. The first two take a
    // byte per sample from each observer (visibleViewshed), a quarter of a float's
    // memory on a large grid.
    const bool count = o.mode == "count";
    std::vector<float> heights;        // min-height
    std::vector<std::uint8_t> seen;    // visible: VisibleCodes, merged by max
    std::vector<std::uint16_t> seers;  // count, kCountNodata where nothing to see
    io::Progress progress("terracast: viewshed " + o.output, true);
    ViewshedStats total;
    for (std::size_t k = 0; k < observers.size(); ++k) {
        ViewshedRequest request;
        request.observerGrid = observers[k].grid;
        request.observerHeightMeters = observers[k].heightMeters;
        request.targetHeightMeters = o.targetHeight;
        request.maxDistanceMeters = o.maxDistance;
        request.mode = mode;
        ViewshedStats stats;
        const double share = 1.0 / double(observers.size());
        auto tick = [&](double f) { progress.update((double(k) + f) * share); };
        if (mode == ViewshedMode::MinHeight) {
            std::vector<float> one = viewshed(terrain, world, request, &stats, tick);
            if (k == 0) {
                heights = std::move(one);
            } else {
                for (std::size_t p = 0; p < n; ++p)
                    if (!std::isnan(one[p]))
                        heights[p] = std::isnan(heights[p]) ? one[p] : std::min(heights[p], one[p]);
            }
        } else {
            std::vector<std::uint8_t> one = visibleViewshed(terrain, world, request, &stats, tick);
            if (count) {
                if (k == 0) seers.assign(n, std::uint16_t(kCountNodata));
                for (std::size_t p = 0; p < n; ++p)
                    if (one[p] != VisibleCodes::kNone)
                        seers[p] = std::uint16_t(
                            (seers[p] == std::uint16_t(kCountNodata) ? 0 : seers[p]) + one[p]);
            } else if (k == 0) {
                seen = std::move(one);
            } else {
                for (std::size_t p = 0; p < n; ++p)
                    if (one[p] != VisibleCodes::kNone)
                        seen[p] =
                            seen[p] == VisibleCodes::kNone ? one[p] : std::max(seen[p], one[p]);
            }
        }
        total.targets += stats.targets;
        total.visible += stats.visible;
        total.exactFallbacks += stats.exactFallbacks;
        total.blockHidden += stats.blockHidden;
        total.seconds += stats.seconds;
        total.traversal += stats.traversal;
    }
    if (auto ok = io::checkMappedFiles(); !ok) throw UserError{ok.error()};

    io::GridRasterSpec spec;
    spec.width = info.width;
    spec.height = info.height;
    spec.geoTransform = info.geoTransform;
    spec.crsWkt = info.crsWkt;
    spec.metadata["TERRACAST_OBSERVERS"] = std::to_string(observers.size());
    spec.metadata["TERRACAST_TARGET_HEIGHT"] = std::to_string(o.targetHeight);
    spec.metadata["TERRACAST_EARTH"] = earth.round ? "round" : "flat";
    if (earth.round) spec.metadata["TERRACAST_REFRACTION"] = std::to_string(earth.refraction);
    if (o.maxDistance > 0) spec.metadata["TERRACAST_MAX_DISTANCE"] = std::to_string(o.maxDistance);
    Status written = success();
    if (mode == ViewshedMode::MinHeight) {
        spec.type = io::GridRasterType::Float32;
        spec.nodata = std::numeric_limits<double>::quiet_NaN();
        spec.description = "least target height above the ground to be seen";
        spec.unit = "m";
        written = io::writeGridRaster(o.output, spec, heights);
    } else if (count) {
        spec.type = io::GridRasterType::UInt16;
        spec.nodata = kCountNodata;
        spec.description = "observers that see the target";
        written = io::writeGridRaster(o.output, spec, seers);
    } else {
        spec.type = io::GridRasterType::Byte;
        spec.nodata = kByteNodata;
        spec.description = "visible (255) or not (0)";
        for (std::uint8_t& v : seen)
            v = v == VisibleCodes::kNone      ? std::uint8_t(kByteNodata)
                : v == VisibleCodes::kVisible ? std::uint8_t(kVisibleValue)
                                              : std::uint8_t(kHiddenValue);
        written = io::writeGridRaster(o.output, spec, seen);
    }
    if (!written) throw UserError{written.error()};
    const double share = total.targets ? 100.0 * double(total.visible) / double(total.targets) : 0;
    std::fprintf(
        stderr,
        "terracast: viewshed: %zu observer%s, %llu targets, %.1f%% %s, %.2f s "
        "(%.1f cells walked per target, %.2f%% on the exact sight line, %.1f%% hidden a block "
        "at a time, %.2f walks in part past the horizon per target)\n",
        observers.size(), observers.size() == 1 ? "" : "s",
        static_cast<unsigned long long>(total.targets), share,
        mode == ViewshedMode::MinHeight ? "visible at the ground" : "visible", total.seconds,
        total.targets ? double(total.traversal.cellsTested) / double(total.targets) : 0.0,
        total.targets ? 100.0 * double(total.exactFallbacks) / double(total.targets) : 0.0,
        total.targets ? 100.0 * double(total.blockHidden) / double(total.targets) : 0.0,
        total.targets ? double(total.traversal.horizonSpans) / double(total.targets) : 0.0);
    std::printf("%s\n", o.output.c_str());
}

}  // namespace

void addViewshedCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "viewshed",
        "what observers see: a GeoTIFF on the DEM's grid (exact sight lines, curvature and "
        "refraction)");
    auto o = std::make_shared<ViewshedOptions>();
    o->dataset.add(*cmd);
    o->earth.add(*cmd);
    o->observers.add(*cmd);
    cmd->add_option("--target-height", o->targetHeight,
                    "height of the target above the ground at each cell, metres")
        ->capture_default_str();
    cmd->add_option("--max-distance", o->maxDistance,
                    "cells farther than this (metres, horizontal) are nodata; 0: no limit")
        ->capture_default_str();
    cmd->add_option("--mode", o->mode,
                    "visible: Byte, 255 seen by an observer, 0 not, 128 nodata; count: UInt16, "
                    "how many observers see it (65535 nodata); min-height: Float32, the least "
                    "height above the ground a target needs to be seen (0: visible; NaN nodata)")
        ->capture_default_str();
    cmd->add_option("-o,--output", o->output, "the GeoTIFF to write")->required();
    cmd->callback([o] { run(*o); });
}

}  // namespace terracast::app
