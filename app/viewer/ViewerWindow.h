#pragma once
// The viewer's window: its state and behaviour, shared by the files of app/viewer/
// (ViewerWindow.cpp: the main loop, frames, camera files and snapshots; Input.cpp:
// mouse, keys and fly controls; HudPanels.cpp: the ImGui panels; ScriptRunner.cpp:
// --script replay). Three threads: this one (GLFW events, controls, HUD, display),
// the render worker (RenderWorker.h) and the FrameLoop's GL thread.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <nlohmann/json.hpp>

#include <terracast/core/CameraControls.h>
#include <terracast/core/CameraFlight.h>
#include <terracast/core/Measurement.h>
#include <terracast/core/Picking.h>
#include <terracast/core/Timing.h>
#include <terracast/gpu/FrameTexture.h>
#include <terracast/gpu/GlContext.h>

#include "RenderWorker.h"
#include "Viewer.h"
#include "ViewerScript.h"

namespace terracast::app::viewer {

using Clock = SteadyClock;
using Json = nlohmann::ordered_json;

/// io::writeTextFile, or a UserError.
void writeText(const std::string& path, const std::string& text, const std::string& what);
/// The pose as `--camera lat,lon,height,heading,pitch,roll --fov F` (HudPanels.cpp).
std::string cameraArgument(const GeodeticPose& p, double fovDeg);

/// One primitive action of a script, run from the main loop. Each kind reads only
/// its own fields.
struct Action {
    enum class Kind {
        Move,
        Press,
        Release,
        Scroll,
        Key,
        FlyTick,
        WaitUntil,
        WaitRefined,
        WaitWindow,
        Step,  ///< a script step run as a whole (size, set, fly-to, files, quit)
    };
    Kind kind = Kind::Step;
    double cursorX = 0, cursorY = 0;        ///< Move: window position, screen coordinates
    double scrollClicks = 0;                ///< Scroll: wheel clicks, + zooms in
    double seconds = 0;                     ///< FlyTick: its length; WaitUntil: the wait
    int windowWidth = 0, windowHeight = 0;  ///< WaitWindow: the size to wait for
    int button = 0;                         ///< Press, Release: GLFW_MOUSE_BUTTON_*
    int key = 0;                            ///< Key, FlyTick: GLFW_KEY_*
    int mods = 0;                           ///< Press, Release, Key: GLFW_MOD_*
    bool endsFrame = false;                 ///< ends this frame's script work
    ScriptStep step;                        ///< for Step, and for messages
};

/// The viewer's state and behaviour; runViewer owns one for the window's lifetime.
class ViewerWindow {
  public:
    /// @attention everything given by reference outlives it; `labels` may be null.
    ViewerWindow(const ViewerSetup& setup, const io::Dataset& dataset,
                 const io::DrapedImagery& imagery, const ViewLabels* labels,
                 const GeodeticPose& home, gpu::GlContext& window, std::vector<ScriptStep> script);

    /// Runs until the window closes or the script ends.
    void run();

  private:
    // ---- input, shared by GLFW callbacks and scripts --------------------------

    void installCallbacks();

    /// Window coordinates → image-plane position of the full-resolution camera.
    glm::dvec2 imagePoint(double x, double y) const;
    /// The pixel under a window position, as `terracast pick --pixel` names it.
    std::pair<int, int> pixelAt(double x, double y) const;
    Camera camera() const { return _controls.camera(_fbWidth, _fbHeight); }

    /// The surface point seen at the pixel under window position (x, y).
    std::optional<SurfacePoint> pickAt(double x, double y) const;
    glm::dvec3 exaggerated(const SurfacePoint& s) const { return s.view; }
    /// What a drag or wheel at (x, y) turns about: the surface point there, else
    /// the point at the distance of the view centre's surface along the ray.
    glm::dvec3 focusAt(double x, double y) const;

    void onCursor(double x, double y);

    void onButton(int button, int action, int mods);

    void onScroll(double clicks);

    void onKey(int key, int mods);

    void onScrollAtCentre(double clicks);

    /// WASD/QE: fly for dt seconds with the keys held now.
    void flyFromKeys(double dt);
    /// The fly axes (forward, right, up) of the keys `held` says are down: W/S, D/A, E/Q.
    template <typename Held>
    static glm::dvec3 flyAxes(Held held) {
        auto axis = [&](int plus, int minus) {
            return (held(plus) ? 1.0 : 0.0) - (held(minus) ? 1.0 : 0.0);
        };
        return {axis(GLFW_KEY_W, GLFW_KEY_S), axis(GLFW_KEY_D, GLFW_KEY_A),
                axis(GLFW_KEY_E, GLFW_KEY_Q)};
    }
    void fly(glm::dvec3 axes, double dt);

    // ---- measurement ----------------------------------------------------------

    void placePoint(double x, double y);
    void measurementChanged();
    /// Key O: the viewshed overlay from the last measured point, or off.
    void toggleObserver();
    /// Key L: the --labels / --peaks names on or off.
    void toggleLabels();

    Json measurementJson() const;

    // ---- camera files, snapshots, fly-to -------------------------------------

    void saveCamera(const std::string& path);
    void loadCamera(const std::string& path);

    static std::string snapshotName();

    /// Writes the refined frame as `render -o path --georef` would.
    void writeSnapshot(const std::string& path);

    /// Starts the animated flight to a typed coordinate; false with a message if
    /// it is not one or is off the dataset.
    bool flyTo(const std::string& text);
    void animate();
    void cancelAnimation() { _animating = false; }

    void setExaggeration(double e);

    // ---- frames ----------------------------------------------------------------

    bool interacting() const;

    /// Asks the worker for the next frame when the view changed or needs refining.
    void requestFrame();
    static bool samePose(const GeodeticPose& a, const GeodeticPose& b);

    void takeFrame();

    /// The shown frame is the full-resolution frame of the current view.
    bool refined() const;

    // ---- drawing ---------------------------------------------------------------

    void drawFrame();

    /// Measurement points and their legs at their projected positions; hidden
    /// where the terrain is in front of them.
    void drawMarkers();
    /// The measured points' pixels in `cam`'s image, nullopt where hidden or off it.
    std::vector<std::optional<glm::dvec2>> markerImagePoints(const Camera& cam) const;
    /// Where the measure panel goes: the right-hand corner covering fewer points.
    ImVec2 measurePanelCorner() const;
    ImVec2 _measurePanelSize{360.0f, 260.0f};  ///< as last drawn

    void drawMainPanel();

    void drawSettings();

    void drawReadout();

    void drawMeasurePanel();

    void saveProfile(const std::string& path);

    void drawHelp();

    void status(const std::string& message);

    // ---- scripts -----------------------------------------------------------------

    /// Expands the next script step into actions.
    void expand(const ScriptStep& s);

    void runScript();

    [[noreturn]] void scriptError(const ScriptStep& s, const std::string& what) const;

    /// Runs one action; false while it waits.
    bool perform(Action& a);

    void runStep(const ScriptStep& s);

    void applySetting(const ScriptStep& s);

    // ---- state ---------------------------------------------------------------

    const ViewerSetup& _setup;
    const io::Dataset& _dataset;
    const io::DrapedImagery& _imagery;
    GLFWwindow* _window;
    Terrain _terrain;  ///< at the current exaggeration; the controls hold a reference
    World _world;      ///< its world frame; the controls hold a reference
    CameraControls _controls;
    CastSettings _cast;
    ShadeSettings _shade;
    int _boxLevel = 0;

    std::vector<ScriptStep> _script;
    std::size_t _nextStep = 0;
    std::deque<Action> _actions;
    std::optional<Clock::time_point> _waitStarted;
    bool _scripted;
    bool _quit = false;

    int _fbWidth = 0, _fbHeight = 0, _winWidth = 0, _winHeight = 0;
    double _cursorX = -1, _cursorY = -1;
    int _button = -1;  ///< the button held, -1 for none
    int _pressMods = 0;
    double _pressX = 0, _pressY = 0;
    bool _dragged = false;
    glm::dvec3 _pivot{0.0};
    Clock::time_point _lastMotion = Clock::now();
    bool _flyMode = false;
    bool _flying = false;

    bool _animating = false;
    CameraFlight _flight;  ///< the fly-to under way while _animating
    Clock::time_point _flightStart;

    RenderWorker _worker;
    gpu::FrameTexture _texture;
    std::optional<Job> _requested;
    std::uint64_t _jobCounter = 0;
    bool _needsJob = false;
    std::optional<Frame> _shown;
    double _msPerPixel = 0;
    std::deque<Clock::time_point> _frameTimes;

    Measurement _measurement;
    std::vector<std::pair<int, int>> _clicks;  ///< the pixel of each point's click
    std::vector<ProfileSample> _profile;
    std::vector<float> _profilePlot;
    /// The line of sight from the second-last measured point (an eye --observer-height up) to the
    /// last (on the ground): what the measure panel and its JSON report.
    struct LineOfSight {
        bool visible = false;
        double clearanceMeters = 0;    ///< least height over the ground (negative: blocked)
        double obstructionMeters = 0;  ///< along the line to the first obstruction
    };
    std::optional<LineOfSight> _lineOfSight;

    bool _hoverDirty = true;
    std::optional<SurfacePoint> _hover;
    SurfaceReadout _hoverReadout;

    bool _showHud = true;
    bool _showHelp = false;
    char _cameraPath[512] = {};
    char _profilePath[512] = {};
    char _flyToText[256] = {};
    std::string _flyToError;
    std::string _status;
    Clock::time_point _statusTime;
    std::optional<std::string> _snapshotPending;
    std::optional<std::string> _screenshotPending;
};

}  // namespace terracast::app::viewer
