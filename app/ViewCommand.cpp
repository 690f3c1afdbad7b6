// terracast view: the interactive viewer.
#include <cmath>
#include <cstdio>
#include <memory>

#include "Commands.h"
#include "viewer/Viewer.h"
#include "viewer/ViewerScript.h"

namespace terracast::app {

void addViewCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "view",
        "explore the dataset in a window: orbit, pan, zoom, fly, fly-to, measure by "
        "clicking (F1 lists the controls)");
    struct Options {
        ViewerSetup setup;
        std::string traversal = "raster+pyramid";
        std::string boxes = "auto";
        bool noVsync = false;
        CameraFileOption cameraFile;
    };
    auto o = std::make_shared<Options>();
    o->setup.view.size = "1280x720";
    o->setup.dataset.add(*cmd);
    o->setup.view.add(*cmd);
    o->setup.imagery.add(*cmd);
    o->setup.shading.add(*cmd);
    o->setup.haze.add(*cmd);
    o->setup.labels.add(*cmd);
    cmd->add_option("--observer-height", o->setup.observerHeightMeters,
                    "the eye above the ground of the observer (key O) and of the measure "
                    "panel's line of sight, metres")
        ->capture_default_str();
    cmd->add_option("--traversal", o->traversal,
                    "start mode: grid | pyramid | raster | raster+pyramid (changeable live)")
        ->capture_default_str();
    cmd->add_option("--boxes", o->boxes, "GPU pass: pyramid level of the boxes, or auto")
        ->capture_default_str();
    cmd->add_option("--script", o->setup.script,
                    "replay input events from FILE (see README: Viewer scripts), then exit");
    cmd->add_flag("--no-vsync", o->noVsync, "do not wait for the display's refresh");
    o->cameraFile.add(*cmd);
    cmd->callback([o, cmd] {
        Options options = *o;
        const auto fileSpec = options.cameraFile.apply(*cmd, options.setup.view);
        options.setup.mode = parseMode(options.traversal);
        options.setup.boxes = parseBoxes(options.boxes);
        options.setup.vsync = !options.noVsync;
        options.setup.shading.validate();
        options.setup.haze.validate();
        if (const double h = options.setup.observerHeightMeters; !(std::isfinite(h) && h >= 0)) {
            char text[96];
            std::snprintf(text, sizeof text,
                          "--observer-height must be a height in metres, 0 or more (got %g)", h);
            throw UserError{text};
        }
        runViewer(options.setup, fileSpec);
    });
}

}  // namespace terracast::app
