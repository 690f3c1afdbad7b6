#pragma once
// `terracast view`: the interactive viewer (GLFW window, Dear ImGui HUD, geodetic
// camera controls, measurement by clicking), drawing the frames the GPU/CPU
// pipeline casts.

#include <optional>
#include <string>

#include "../Options.h"
#include "../ViewLabels.h"

namespace terracast::app {

namespace viewer {
/// The viewer's observers and sight lines: an eye this high above the ground (the
/// default of --observer-height).
inline constexpr double kObserverEyeMeters = 1.7;
}  // namespace viewer

/// Everything the viewer starts from (the command line of `terracast view`).
struct ViewerSetup {
    DatasetOptions dataset;
    ViewOptions view;  ///< the start camera; --size is the window size
    ImageryFlags imagery;
    ShadingFlags shading;
    HazeOption haze;
    LabelOptions labels;  ///< --labels / --peaks: names over every frame (key L)
    /// --observer-height: the eye above the ground (m) of the viewshed overlay (key O)
    /// and of the measure panel's line of sight.
    double observerHeightMeters = viewer::kObserverEyeMeters;
    TraversalMode mode = TraversalMode::RasterPyramid;
    gpu::BoxChoice boxes;
    std::string script;  ///< --script FILE: replay input, then exit
    bool vsync = true;
};

/// Opens the window and runs until it is closed (or the script ends). Throws
/// UserError for bad input (before the window opens), no display, a failing script
/// step.
void runViewer(const ViewerSetup& setup, const std::optional<CameraSpec>& fileSpec);

}  // namespace terracast::app
