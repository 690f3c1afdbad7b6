// `terracast view`: opens the dataset and the window, sets up Dear ImGui and runs
// the ViewerWindow until it closes or its script ends.
#include "Viewer.h"

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include "ViewerWindow.h"

namespace terracast::app {

void runViewer(const ViewerSetup& setup, const std::optional<CameraSpec>& fileSpec) {
    std::vector<ScriptStep> script;
    if (!setup.script.empty()) {
        auto parsed = readViewerScript(setup.script);
        if (!parsed) throw UserError{parsed.error()};
        script = std::move(parsed).value();
    }
    const auto [width, height] = setup.view.imageSize();
    const io::Dataset dataset = setup.dataset.open();
    const CameraSpec spec = fileSpec ? *fileSpec : setup.view.spec();
    const Terrain terrain = setup.view.terrain(dataset);
    const GeodeticPose home =
        resolvePose(dataset, terrain, dataset.world(terrain), spec, width, height);
    ViewerSetup s = setup;
    s.view.fovDeg = spec.fovDeg;
    const io::DrapedImagery imagery = setup.imagery.load(dataset);
    // Read and checked before the window opens, as render does: a bad file is one
    // line and exit 1.
    std::optional<ViewLabels> labels;
    if (setup.labels.any()) labels.emplace(setup.labels, terrain, dataset.world(terrain));

    gpu::GlContextOptions glOptions;
    glOptions.debug = false;
    auto window = gpu::GlContext::createWindow(width, height, "terracast", glOptions);
    if (!window)
        throw UserError{"view: cannot open a window (" + window.error() +
                        "); is DISPLAY set? Headless, run it under xvfb-run"};
    gpu::GlContext& context = *window.value();
    if (auto ok = context.makeCurrent(); !ok) throw UserError{"view: " + ok.error()};
    glfwSwapInterval(setup.vsync && setup.script.empty() ? 1 : 0);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the user's directory
    ImGui::StyleColorsDark();
    {
        // Created first, so its callbacks are installed before the backend's,
        // which chain to them.
        viewer::ViewerWindow viewer(s, dataset, imagery, labels ? &*labels : nullptr, home, context,
                                    std::move(script));
        ImGui_ImplGlfw_InitForOpenGL(context.window(), true);
        ImGui_ImplOpenGL3_Init("#version 330 core");
        struct Shutdown {
            ~Shutdown() {
                ImGui_ImplOpenGL3_Shutdown();
                ImGui_ImplGlfw_Shutdown();
            }
        } shutdown;
        viewer.run();
    }
    ImGui::DestroyContext();
    context.releaseCurrent();
}

}  // namespace terracast::app
