// The interactive viewer. Three threads: this one (GLFW events, controls, HUD,
// display), the render worker (the FrameLoop: CPU cast and shading), and the
// FrameLoop's GL thread (GPU start distances for the next frame, Balciunas et al.
// 2006). The window shows the newest finished frame; while the camera moves the
// worker casts at a reduced resolution and refines to full resolution when it stops.
#include "Viewer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include <terracast/core/CameraControls.h>
#include <terracast/core/GeoCoordinates.h>
#include <terracast/core/Measurement.h>
#include <terracast/core/Picking.h>
#include <terracast/gpu/GlContext.h>
#include <terracast/io/ImageOutput.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/TextFile.h>
#include <terracast/io/ViewExport.h>

#include "ViewerScript.h"

namespace terracast::app {

namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// What the cast depends on: a change rebuilds the worker's FrameLoop.
struct CastSettings {
    double exaggeration = 1;
    TraversalMode mode = TraversalMode::RasterPyramid;
    gpu::BoxChoice boxes;
    bool operator==(const CastSettings& o) const {
        return exaggeration == o.exaggeration && mode == o.mode &&
               boxes.automatic == o.boxes.automatic && boxes.level == o.boxes.level;
    }
};

/// What only the shading depends on.
struct ShadeSettings {
    double sunAzimuth = 315;
    double sunAltitude = 45;
    bool shadows = false;
    bool imagery = true;
    bool colorRamp = true;  ///< the --color-ramp file when one was given, else the tint
    bool operator==(const ShadeSettings&) const = default;
};

/// One frame the main thread asks for.
struct Job {
    std::uint64_t id = 0;
    GeodeticPose pose;
    double fovDeg = 45;
    int width = 0, height = 0;
    bool full = false;  ///< full resolution (the refined frame)
    CastSettings cast;
    ShadeSettings shade;
};

/// One frame the worker finished.
struct Frame {
    Job job;
    Camera camera;
    HitBuffer hits;
    RgbImage image;
    FrameStats stats;
    double shadeMs = 0;
};

/// The render worker: casts and shades the newest job through a FrameLoop (which
/// overlaps the GPU pass of the next job with the CPU cast of this one).
class RenderWorker {
  public:
    RenderWorker(const io::Dataset& dataset, const io::DrapedImagery& imagery,
                 const ViewerSetup& setup)
        : _dataset(dataset), _imagery(imagery), _setup(setup), _thread([this] { run(); }) {}
    ~RenderWorker() {
        {
            std::lock_guard lock(_mutex);
            _stop = true;
        }
        _wake.notify_all();
        _thread.join();
    }
    RenderWorker(const RenderWorker&) = delete;
    RenderWorker& operator=(const RenderWorker&) = delete;

    /// Replaces any job not yet started.
    void submit(const Job& job) {
        {
            std::lock_guard lock(_mutex);
            _pending = job;
        }
        _wake.notify_all();
    }
    /// The newest finished frame, once.
    std::optional<Frame> take() {
        std::lock_guard lock(_mutex);
        std::optional<Frame> f = std::move(_done);
        _done.reset();
        return f;
    }
    /// True while a job waits or is being cast.
    bool busy() const {
        std::lock_guard lock(_mutex);
        return _pending.has_value() || _working > 0;
    }
    std::string error() const {
        std::lock_guard lock(_mutex);
        return _error;
    }
    std::string gpuSummary() const {
        std::lock_guard lock(_mutex);
        return _gpuSummary;
    }
    TraversalMode activeMode() const {
        std::lock_guard lock(_mutex);
        return _activeMode;
    }

  private:
    void run() {
        try {
            loop();
        } catch (const UserError& e) {
            std::lock_guard lock(_mutex);
            _error = e.message;
        } catch (const std::exception& e) {
            std::lock_guard lock(_mutex);
            _error = e.what();
        }
        glfwPostEmptyEvent();
    }

    void loop() {
        for (;;) {
            CastSettings settings;
            {
                std::unique_lock lock(_mutex);
                _wake.wait(lock, [&] { return _stop || _pending.has_value(); });
                if (_stop) return;
                settings = _pending->cast;
            }
            const Terrain terrain =
                _dataset.terrain(settings.exaggeration, _setup.view.earth.model());
            const World world = _dataset.world(terrain);
            FrameLoop frames = openFrameLoop(terrain, settings.mode, settings.boxes);
            {
                std::lock_guard lock(_mutex);
                _activeMode = frames.mode();
                _gpuSummary = frames.gpuSummary();
            }
            std::deque<Job> inFlight;  // jobs handed to the loop, in order
            const Status streamed = frames.stream(
                [&](bool wait) -> std::optional<Camera> {
                    std::unique_lock lock(_mutex);
                    if (wait) _wake.wait(lock, [&] { return _stop || _pending.has_value(); });
                    // New cast settings end this loop; the next one takes the job.
                    if (_stop || !_pending || !(_pending->cast == settings)) return std::nullopt;
                    inFlight.push_back(*_pending);
                    _pending.reset();
                    ++_working;
                    const Job& job = inFlight.back();
                    return cameraFromPose(world, job.pose, job.fovDeg, job.width, job.height);
                },
                [&](std::size_t, const Camera& camera, const HitBuffer& hits,
                    const FrameStats& stats) {
                    Frame frame;
                    frame.job = inFlight.front();
                    inFlight.pop_front();
                    const auto shadeStart = Clock::now();
                    frame.image =
                        shadeFrame(terrain, camera, hits, shading(frame.job, world, camera));
                    frame.shadeMs = 1000.0 * secondsSince(shadeStart);
                    frame.camera = camera;
                    frame.hits = hits;
                    frame.stats = stats;
                    frame.stats.startDistance = {};  // valid only during this call
                    {
                        std::lock_guard lock(_mutex);
                        _done = std::move(frame);
                        --_working;
                    }
                    glfwPostEmptyEvent();  // wakes the main loop
                });
            if (!streamed) throw UserError{streamed.error()};
        }
    }

    /// The job's shading: the camera-independent part (which reads the ramp file)
    /// once per shade settings, oriented at each camera.
    ShadingOptions shading(const Job& job, const World& world, const Camera& camera) {
        if (!_shadeKey || !(*_shadeKey == job.shade)) {
            ShadingFlags flags = _setup.shading;
            flags.sunAzimuth = job.shade.sunAzimuth;
            flags.sunAltitude = job.shade.sunAltitude;
            flags.shadows = job.shade.shadows;
            if (!job.shade.colorRamp) flags.colorRamp.clear();
            static const io::DrapedImagery kNoImagery;
            _shadeBase =
                perspectiveShading(flags, _setup.imagery, job.shade.imagery ? _imagery : kNoImagery,
                                   _dataset, _setup.haze);
            _shadeKey = job.shade;
        }
        ShadingOptions s = _shadeBase;
        orientShading(s, world, camera);
        return s;
    }
    const io::Dataset& _dataset;
    const io::DrapedImagery& _imagery;
    const ViewerSetup& _setup;
    mutable std::mutex _mutex;
    std::condition_variable _wake;
    std::optional<Job> _pending;
    std::optional<Frame> _done;
    std::optional<ShadeSettings> _shadeKey;  ///< what _shadeBase was made for (worker only)
    ShadingOptions _shadeBase;
    int _working = 0;
    bool _stop = false;
    std::string _error;
    std::string _gpuSummary;
    TraversalMode _activeMode = TraversalMode::Pyramid;
    std::thread _thread;  // last: started once everything above exists
};

/// A texture holding the displayed frame, drawn by blitting it to the window.
class FrameTexture {
  public:
    FrameTexture() {
        glGenTextures(1, &_texture);
        glGenFramebuffers(1, &_fbo);
    }
    ~FrameTexture() {
        glDeleteFramebuffers(1, &_fbo);
        glDeleteTextures(1, &_texture);
    }
    FrameTexture(const FrameTexture&) = delete;
    FrameTexture& operator=(const FrameTexture&) = delete;

    void upload(const RgbImage& image) {
        glBindTexture(GL_TEXTURE_2D, _texture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        if (image.width != _width || image.height != _height) {
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, image.width, image.height, 0, GL_RGB,
                         GL_UNSIGNED_BYTE, image.rgb.data());
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
            glBindFramebuffer(GL_READ_FRAMEBUFFER, _fbo);
            glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                                   _texture, 0);
            glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
            _width = image.width;
            _height = image.height;
        } else {
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, image.width, image.height, GL_RGB,
                            GL_UNSIGNED_BYTE, image.rgb.data());
        }
        glBindTexture(GL_TEXTURE_2D, 0);
    }

    /// Draws the frame over the whole framebuffer (row 0 of the image at the top).
    void draw(int fbWidth, int fbHeight) const {
        if (_width == 0) return;
        glBindFramebuffer(GL_READ_FRAMEBUFFER, _fbo);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
        glBlitFramebuffer(0, 0, _width, _height, 0, fbHeight, fbWidth, 0, GL_COLOR_BUFFER_BIT,
                          _width == fbWidth && _height == fbHeight ? GL_NEAREST : GL_LINEAR);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    }

  private:
    GLuint _texture = 0, _fbo = 0;
    int _width = 0, _height = 0;
};

/// The window's pixels as they are now (back buffer), row 0 at the top.
RgbImage readWindow(int fbWidth, int fbHeight) {
    RgbImage image;
    image.width = fbWidth;
    image.height = fbHeight;
    image.rgb.resize(std::size_t(fbWidth) * std::size_t(fbHeight) * 3);
    std::vector<std::uint8_t> rows(image.rgb.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, fbWidth, fbHeight, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
    const std::size_t stride = std::size_t(fbWidth) * 3;
    for (int y = 0; y < fbHeight; ++y)
        std::copy_n(rows.data() + std::size_t(fbHeight - 1 - y) * stride, stride,
                    image.rgb.data() + std::size_t(y) * stride);
    return image;
}

std::string cameraArgument(const GeodeticPose& p, double fovDeg) {
    char fov[32];
    std::snprintf(fov, sizeof fov, "%.3f", fovDeg);
    return "--camera " + poseString(p) + " --fov " + fov;
}

const char* compassPoint(double azimuthDeg) {
    static const char* names[] = {"N", "NE", "E", "SE", "S", "SW", "W", "NW"};
    if (!std::isfinite(azimuthDeg)) return "flat";
    return names[int(std::floor(std::fmod(azimuthDeg + 22.5, 360.0) / 45.0)) % 8];
}

std::string formatDistance(double meters) {
    char buf[64];
    if (std::abs(meters) >= 10000)
        std::snprintf(buf, sizeof buf, "%.2f km", meters / 1000.0);
    else
        std::snprintf(buf, sizeof buf, "%.1f m", meters);
    return buf;
}

/// io::writeTextFile, or a UserError.
void writeText(const std::string& path, const std::string& text, const std::string& what) {
    if (auto ok = io::writeTextFile(path, text, what); !ok) throw UserError{ok.error()};
}

/// One primitive action of a script, run from the main loop.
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
    double x = 0, y = 0;  ///< position or scroll amount or seconds
    int code = 0;         ///< button or key
    int mods = 0;
    bool consumesFrame = false;  ///< ends this frame's script work
    ScriptStep step;             ///< for Step, and for messages
};

/// The viewer's state and behaviour; runViewer owns one for the window's lifetime.
class Viewer {
  public:
    Viewer(const ViewerSetup& setup, const io::Dataset& dataset, const io::DrapedImagery& imagery,
           const GeodeticPose& home, gpu::GlContext& window, std::vector<ScriptStep> script)
        : _setup(setup),
          _dataset(dataset),
          _imagery(imagery),
          _window(window.window()),
          _terrain(setup.view.terrain(dataset)),
          _world(dataset.world(_terrain)),
          _controls(_terrain, _world, home, setup.view.fovDeg),
          _script(std::move(script)),
          _scripted(!_setup.script.empty()),
          _worker(dataset, imagery, setup) {
        _cast.exaggeration = setup.view.exaggeration;
        _cast.mode = setup.mode;
        _cast.boxes = setup.boxes;
        _shade.sunAzimuth = setup.shading.sunAzimuth;
        _shade.sunAltitude = setup.shading.sunAltitude;
        _shade.shadows = setup.shading.shadows;
        _shade.colorRamp = !setup.shading.colorRamp.empty();
        _shade.imagery = !imagery.layers().empty();
        _boxLevel = setup.boxes.level;
        std::snprintf(_cameraPath, sizeof _cameraPath, "view.camera.json");
        std::snprintf(_profilePath, sizeof _profilePath, "profile.csv");
        glfwSetWindowUserPointer(_window, this);
        installCallbacks();
    }

    /// Runs until the window closes or the script ends.
    void run() {
        auto last = Clock::now();
        while (!glfwWindowShouldClose(_window) && !_quit) {
            // Idle: wait for input or a finished frame (the worker posts an event).
            if (_scripted || _animating || _flying || _worker.busy() || _needsJob)
                glfwWaitEventsTimeout(1.0 / 120.0);
            else
                glfwWaitEventsTimeout(0.25);
            const double dt = std::min(0.1, secondsSince(last));
            last = Clock::now();
            if (const std::string e = _worker.error(); !e.empty()) throw UserError{e};
            glfwGetFramebufferSize(_window, &_fbWidth, &_fbHeight);
            glfwGetWindowSize(_window, &_winWidth, &_winHeight);
            if (_fbWidth <= 0 || _fbHeight <= 0) continue;  // minimised
            if (_scripted) runScript();
            if (!_scripted) flyFromKeys(dt);
            animate();
            takeFrame();
            requestFrame();
            drawFrame();
        }
    }

  private:
    // ---- input, shared by GLFW callbacks and scripts --------------------------

    void installCallbacks() {
        // Installed before ImGui's backend, which chains to them.
        glfwSetCursorPosCallback(_window, [](GLFWwindow* w, double x, double y) {
            auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
            if (!v->_scripted) v->onCursor(x, y);
        });
        glfwSetMouseButtonCallback(_window, [](GLFWwindow* w, int button, int action, int mods) {
            auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
            if (v->_scripted) return;
            if (action == GLFW_PRESS && ImGui::GetIO().WantCaptureMouse) return;
            v->onButton(button, action, mods);
        });
        glfwSetScrollCallback(_window, [](GLFWwindow* w, double, double dy) {
            auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
            if (v->_scripted || ImGui::GetIO().WantCaptureMouse) return;
            v->onScroll(dy);
        });
        glfwSetKeyCallback(_window, [](GLFWwindow* w, int key, int, int action, int mods) {
            auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
            if (v->_scripted || ImGui::GetIO().WantCaptureKeyboard) return;
            if (action == GLFW_PRESS || action == GLFW_REPEAT) v->onKey(key, mods);
        });
    }

    /// Window coordinates → image-plane position of the full-resolution camera.
    glm::dvec2 imagePoint(double x, double y) const {
        const double sx = _winWidth > 0 ? double(_fbWidth) / _winWidth : 1.0;
        const double sy = _winHeight > 0 ? double(_fbHeight) / _winHeight : 1.0;
        return {x * sx, y * sy};
    }
    /// The pixel under a window position, as `terracast pick --pixel` names it.
    std::pair<int, int> pixelAt(double x, double y) const {
        const glm::dvec2 p = imagePoint(x, y);
        return {std::clamp(int(std::floor(p.x)), 0, _fbWidth - 1),
                std::clamp(int(std::floor(p.y)), 0, _fbHeight - 1)};
    }
    Camera camera() const { return _controls.camera(_fbWidth, _fbHeight); }

    /// The surface point seen at the pixel under window position (x, y).
    std::optional<SurfacePoint> pickAt(double x, double y) const {
        const auto [px, py] = pixelAt(x, y);
        return pickImagePoint(_terrain, _world, camera(), px + 0.5, py + 0.5);
    }
    glm::dvec3 exaggerated(const SurfacePoint& s) const { return s.view; }
    /// What a drag or wheel at (x, y) turns about: the surface point there, else
    /// the point at the distance of the view centre's surface along the ray.
    glm::dvec3 focusAt(double x, double y) const {
        if (const auto s = pickAt(x, y)) return exaggerated(*s);
        const Camera cam = camera();
        double distance = std::max(100.0, _controls.heightAboveTerrainMeters());
        if (const auto c = pickAt(0.5 * _winWidth, 0.5 * _winHeight))
            distance = glm::length(exaggerated(*c) - cam.position);
        const glm::dvec2 p = imagePoint(x, y);
        return cam.position + glm::normalize(cam.dirThrough(p.x, p.y)) * distance;
    }

    void onCursor(double x, double y) {
        const double dx = x - _cursorX, dy = y - _cursorY;
        _cursorX = x;
        _cursorY = y;
        _hoverDirty = true;
        if (_button < 0) return;
        if (std::hypot(x - _pressX, y - _pressY) > 3.0) _dragged = true;
        if (!_dragged) return;
        cancelAnimation();
        const bool lookMode = (_pressMods & GLFW_MOD_SHIFT) || _flyMode;
        if (_button == GLFW_MOUSE_BUTTON_LEFT && lookMode) {
            // Heading/tilt in place: a window width turns 90°, a height tilts 45°.
            _controls.look(90.0 * dx / std::max(1, _winWidth),
                           -45.0 * dy / std::max(1, _winHeight));
        } else if (_button == GLFW_MOUSE_BUTTON_LEFT) {
            // Orbit: a window width turns 180°, a height tilts 90°; dragging up
            // lowers the view towards the horizon.
            _controls.orbit(_pivot, -180.0 * dx / std::max(1, _winWidth),
                            90.0 * dy / std::max(1, _winHeight));
        } else {
            const Camera cam = camera();
            const glm::dvec2 p = imagePoint(x, y);
            _controls.pan(_pivot, WorldRay{cam.position, glm::normalize(cam.dirThrough(p.x, p.y))});
        }
        _lastMotion = Clock::now();
    }

    void onButton(int button, int action, int mods) {
        if (action == GLFW_PRESS) {
            if (_button >= 0) return;
            _button = button;
            _pressMods = mods;
            _pressX = _cursorX;
            _pressY = _cursorY;
            _dragged = false;
            _pivot = focusAt(_cursorX, _cursorY);
            return;
        }
        if (button != _button) return;
        const bool click = !_dragged && button == GLFW_MOUSE_BUTTON_LEFT;
        _button = -1;
        if (click) placePoint(_cursorX, _cursorY);
    }

    void onScroll(double clicks) {
        cancelAnimation();
        _controls.zoom(focusAt(_cursorX, _cursorY), std::pow(0.8, clicks));
        _lastMotion = Clock::now();
        _hoverDirty = true;
    }

    void onKey(int key, int mods) {
        const bool ctrl = mods & GLFW_MOD_CONTROL;
        const bool shift = mods & GLFW_MOD_SHIFT;
        switch (key) {
            case GLFW_KEY_HOME:
                cancelAnimation();
                _controls.reset();
                break;
            case GLFW_KEY_F1:
                _showHelp = !_showHelp;
                break;
            case GLFW_KEY_SLASH:
                if (shift) _showHelp = !_showHelp;
                break;
            case GLFW_KEY_H:
                _showHud = !_showHud;
                break;
            case GLFW_KEY_F:
                _flyMode = !_flyMode;
                status(_flyMode ? "fly mode: left drag looks around, WASD/QE fly"
                                : "orbit mode: left drag orbits");
                break;
            case GLFW_KEY_C:
                if (ctrl) {
                    ImGui::SetClipboardText(_measurement.text().c_str());
                    status("copied the measurements");
                } else {
                    const std::string camera =
                        cameraArgument(_controls.pose(), _controls.fovYDeg());
                    ImGui::SetClipboardText(camera.c_str());
                    status("copied " + camera);
                }
                break;
            case GLFW_KEY_S:
                if (ctrl) saveCamera(_cameraPath);
                break;
            case GLFW_KEY_L:
                if (ctrl) loadCamera(_cameraPath);
                break;
            case GLFW_KEY_F12:
            case GLFW_KEY_P:
                _snapshotPending = snapshotName();
                break;
            case GLFW_KEY_BACKSPACE:
            case GLFW_KEY_Z:
                if (key == GLFW_KEY_BACKSPACE || ctrl) {
                    _measurement.undo();
                    measurementChanged();
                }
                break;
            case GLFW_KEY_DELETE:
            case GLFW_KEY_ESCAPE:
                _measurement.clear();
                measurementChanged();
                break;
            case GLFW_KEY_LEFT:
            case GLFW_KEY_RIGHT:
                _controls.look(key == GLFW_KEY_LEFT ? -5.0 : 5.0, 0.0);
                _lastMotion = Clock::now();
                break;
            case GLFW_KEY_UP:
            case GLFW_KEY_DOWN:
                _controls.look(0.0, key == GLFW_KEY_UP ? 3.0 : -3.0);
                _lastMotion = Clock::now();
                break;
            case GLFW_KEY_PAGE_UP:
            case GLFW_KEY_PAGE_DOWN:
                onScrollAtCentre(key == GLFW_KEY_PAGE_UP ? 1.0 : -1.0);
                break;
            default:
                break;
        }
    }

    void onScrollAtCentre(double clicks) {
        const double x = _cursorX, y = _cursorY;
        _cursorX = 0.5 * _winWidth;
        _cursorY = 0.5 * _winHeight;
        onScroll(clicks);
        _cursorX = x;
        _cursorY = y;
    }

    /// WASD/QE: fly for dt seconds with the keys held now.
    void flyFromKeys(double dt) {
        if (ImGui::GetIO().WantCaptureKeyboard) {
            _flying = false;
            return;
        }
        fly(flyAxes([&](int key) { return glfwGetKey(_window, key) == GLFW_PRESS; }), dt);
    }
    /// The fly axes (forward, right, up) of the keys `held` says are down: W/S, D/A, E/Q.
    template <typename Held>
    static glm::dvec3 flyAxes(Held held) {
        auto axis = [&](int plus, int minus) {
            return (held(plus) ? 1.0 : 0.0) - (held(minus) ? 1.0 : 0.0);
        };
        return {axis(GLFW_KEY_W, GLFW_KEY_S), axis(GLFW_KEY_D, GLFW_KEY_A),
                axis(GLFW_KEY_E, GLFW_KEY_Q)};
    }
    void fly(glm::dvec3 axes, double dt) {
        _flying = axes != glm::dvec3(0.0);
        if (!_flying) return;
        cancelAnimation();
        _controls.fly(axes, dt);
        _lastMotion = Clock::now();
        _hoverDirty = true;
    }

    // ---- measurement ----------------------------------------------------------

    void placePoint(double x, double y) {
        const auto s = pickAt(x, y);
        if (!s) {
            status("no terrain under the cursor: no point placed");
            return;
        }
        _measurement.add(measuredPoint(*s));
        const auto [px, py] = pixelAt(x, y);
        _clicks.push_back({px, py});
        measurementChanged();
    }
    void measurementChanged() {
        _clicks.resize(std::min(_clicks.size(), _measurement.points().size()));
        _profile = elevationProfile(_terrain, _dataset.geo(), _measurement.points());
        _profilePlot.clear();
        for (const ProfileSample& p : _profile)
            _profilePlot.push_back(std::isnan(p.elevation) ? NAN : float(p.elevation));
    }

    Json measurementJson() const {
        Json points = Json::array();
        for (std::size_t k = 0; k < _measurement.points().size(); ++k) {
            const MeasuredPoint& p = _measurement.points()[k];
            const CoordinateText text = formatCoordinate(p.latDeg, p.lonDeg);
            Json j;
            if (k < _clicks.size()) j["pixel"] = {_clicks[k].first, _clicks[k].second};
            j["lat"] = p.latDeg;
            j["lon"] = p.lonDeg;
            j["elevation"] = p.elevation;
            j["x"] = p.crs.x;
            j["y"] = p.crs.y;
            j["dms"] = text.dms;
            j["utm"] = text.utm;
            j["mgrs"] = text.mgrs;
            points.push_back(j);
        }
        Json segments = Json::array();
        for (const MeasuredSegment& s : _measurement.segments())
            segments.push_back({{"geodesic_m", s.geodesicMeters},
                                {"azimuth_deg", s.azimuthDeg},
                                {"slant_m", s.slantMeters},
                                {"height_difference", s.heightDifference}});
        Json out;
        out["points"] = points;
        out["segments"] = segments;
        out["total_geodesic_m"] = _measurement.totalGeodesicMeters();
        out["profile_samples"] = _profile.size();
        out["height_unit"] = _dataset.info().heightUnit;
        return out;
    }

    // ---- camera files, snapshots, fly-to -------------------------------------

    void saveCamera(const std::string& path) {
        try {
            orUserError(io::writeCameraFile(
                path, io::cameraRecord(_dataset, _terrain, _controls.pose(), _controls.fovYDeg(),
                                       _fbWidth, _fbHeight)));
            status("wrote " + path);
        } catch (const UserError& e) {
            if (_scripted) throw;
            status(e.message);
        }
    }
    void loadCamera(const std::string& path) {
        try {
            const io::CameraRecord r = orUserError(io::readCameraFile(path));
            cancelAnimation();
            _controls.setFov(r.fovDeg);
            _controls.setPose(r.pose);
            if (r.exaggeration != _cast.exaggeration) setExaggeration(r.exaggeration);
            _lastMotion = Clock::now();
            status("loaded " + path);
        } catch (const UserError& e) {
            if (_scripted) throw;
            status(e.message);
        }
    }

    static std::string snapshotName() {
        const std::time_t now = std::time(nullptr);
        char buf[64];
        std::strftime(buf, sizeof buf, "terracast_%Y%m%d_%H%M%S.png", std::localtime(&now));
        return buf;
    }

    /// Writes the refined frame as `render -o path --georef` would.
    void writeSnapshot(const std::string& path) {
        const Frame& f = *_shown;
        const Terrain terrain =
            _dataset.terrain(f.job.cast.exaggeration, _setup.view.earth.model());
        io::OutputSet outputs;  // the image, its .georef.tif and .camera.json: all or none
        orUserError(io::stageViewImage(outputs, path, _dataset, terrain, f.job.pose, f.camera,
                                       f.image, toString(_worker.activeMode())));
        orUserError(
            io::stageViewGeoref(outputs, path, _dataset, terrain, f.job.pose, f.camera, f.hits));
        orUserError(io::commitView(outputs));
        status("wrote " + path + " (+ .georef.tif, .camera.json)");
    }

    /// Starts the animated flight to a typed coordinate; false with a message if
    /// it is not one or is off the dataset.
    bool flyTo(const std::string& text) {
        const auto target = parseCoordinate(text);
        if (!target) {
            _flyToError = target.error();
            return false;
        }
        const auto ground = _dataset.heightAt(target->lonDeg, target->latDeg);
        if (!ground) {
            _flyToError = text + ": outside the dataset (or in a hole)";
            return false;
        }
        _flyToError.clear();
        // Look at the point from the current distance to the ground (bounded),
        // keeping the heading, at least 30° down.
        OrbitPose orbit;
        orbit.latDeg = target->latDeg;
        orbit.lonDeg = target->lonDeg;
        orbit.headingDeg = _controls.pose().headingDeg;
        orbit.pitchDeg = std::min(-30.0, _controls.pose().pitchDeg);
        orbit.rangeMeters = std::clamp(_controls.heightAboveTerrainMeters() * 2.0, 500.0, 50e3);
        GeodeticPose goal = poseFromOrbit(_world, orbit, *ground);
        _animFrom = _controls.pose();
        _animTo = goal;
        _animStart = Clock::now();
        // Longer flights take longer, 1..4 s.
        const double hop =
            std::hypot(goal.latDeg - _animFrom.latDeg, goal.lonDeg - _animFrom.lonDeg);
        _animSeconds = std::clamp(1.0 + std::log10(1.0 + hop * 100.0), 1.0, 4.0);
        _animating = true;
        return true;
    }
    void animate() {
        if (!_animating) return;
        const double u = std::min(1.0, secondsSince(_animStart) / _animSeconds);
        const double s = u * u * (3.0 - 2.0 * u);  // smoothstep: ease in and out
        GeodeticPose p = _animTo;
        if (u < 1.0) {
            auto lerp = [s](double a, double b) { return a + (b - a) * s; };
            p.latDeg = lerp(_animFrom.latDeg, _animTo.latDeg);
            p.lonDeg = lerp(_animFrom.lonDeg, _animTo.lonDeg);
            // Rise in the middle of a long flight so the view overlooks the way.
            const double rise = 4.0 * s * (1.0 - s) * 0.25 *
                                std::abs(_animTo.heightMeters - _animFrom.heightMeters);
            p.heightMeters = lerp(_animFrom.heightMeters, _animTo.heightMeters) + rise;
            double dh = std::fmod(_animTo.headingDeg - _animFrom.headingDeg + 540.0, 360.0) - 180.0;
            p.headingDeg = _animFrom.headingDeg + dh * s;
            p.pitchDeg = lerp(_animFrom.pitchDeg, _animTo.pitchDeg);
        } else {
            _animating = false;
        }
        _controls.setPose(p);
        _lastMotion = Clock::now();
        _hoverDirty = true;
    }
    void cancelAnimation() { _animating = false; }

    void setExaggeration(double e) {
        e = std::clamp(e, 0.1, 100.0);
        _cast.exaggeration = e;
        const GeodeticPose pose = _controls.pose();
        _terrain = _dataset.terrain(e, _setup.view.earth.model());  // the controls see
        _world = _dataset.world(_terrain);                          // the new frame
        _controls.setPose(pose);
        _hoverDirty = true;
    }

    // ---- frames ----------------------------------------------------------------

    bool interacting() const {
        return _button >= 0 || _animating || _flying || secondsSince(_lastMotion) < 0.15;
    }

    /// Asks the worker for the next frame when the view changed or needs refining.
    void requestFrame() {
        Job job;
        job.pose = _controls.pose();
        job.fovDeg = _controls.fovYDeg();
        job.cast = _cast;
        job.shade = _shade;
        job.full = !interacting();
        double scale = 1.0;
        if (!job.full) {
            // Fluid motion: a resolution the last full frames say casts in ~40 ms.
            const double pixels = double(_fbWidth) * _fbHeight;
            const double fullMs = _msPerPixel * pixels;
            scale = fullMs > 0 ? std::clamp(std::sqrt(40.0 / fullMs), 0.2, 1.0) : 0.5;
            if (scale > 0.9) job.full = true;
        }
        job.width = job.full ? _fbWidth : std::max(16, int(_fbWidth * scale));
        job.height = job.full ? _fbHeight : std::max(9, int(_fbHeight * scale));
        const bool same = _requested && samePose(_requested->pose, job.pose) &&
                          _requested->fovDeg == job.fovDeg && _requested->cast == job.cast &&
                          _requested->shade == job.shade && _requested->width == job.width &&
                          _requested->height == job.height && _requested->full == job.full;
        _needsJob = false;
        if (same) return;
        // A moving camera asks at most once per finished frame: no backlog.
        if (!job.full && _worker.busy()) {
            _needsJob = true;
            return;
        }
        job.id = ++_jobCounter;
        _requested = job;
        _worker.submit(job);
    }
    static bool samePose(const GeodeticPose& a, const GeodeticPose& b) {
        return a.latDeg == b.latDeg && a.lonDeg == b.lonDeg && a.heightMeters == b.heightMeters &&
               a.headingDeg == b.headingDeg && a.pitchDeg == b.pitchDeg && a.rollDeg == b.rollDeg;
    }

    void takeFrame() {
        auto frame = _worker.take();
        if (!frame) return;
        // A cache truncated or rewritten under the viewer: stop, never show what was
        // cast from it.
        if (auto ok = io::checkMappedFiles(); !ok) throw UserError{ok.error()};
        const double pixels = double(frame->job.width) * frame->job.height;
        if (frame->job.full && pixels > 0)
            _msPerPixel = (frame->stats.castMs + frame->shadeMs) / pixels;
        _frameTimes.push_back(Clock::now());
        while (_frameTimes.size() > 1 && secondsSince(_frameTimes.front()) > 2.0)
            _frameTimes.pop_front();
        _texture.upload(frame->image);
        _shown = std::move(frame);
    }

    /// The shown frame is the full-resolution frame of the current view.
    bool refined() const {
        return _shown && _shown->job.full && !_animating && _requested &&
               _shown->job.id == _requested->id && _shown->job.width == _fbWidth &&
               _shown->job.height == _fbHeight;
    }

    // ---- drawing ---------------------------------------------------------------

    void drawFrame() {
        glViewport(0, 0, _fbWidth, _fbHeight);
        glClearColor(0.08f, 0.09f, 0.11f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        _texture.draw(_fbWidth, _fbHeight);

        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGuiIO& io = ImGui::GetIO();
        if (_scripted) {
            // The scripted cursor, not wherever the X pointer is.
            io.MousePos = ImVec2(float(_cursorX), float(_cursorY));
            for (bool& down : io.MouseDown) down = false;
        }
        ImGui::NewFrame();
        drawMarkers();
        if (_showHud) {
            drawMainPanel();
            drawReadout();
            drawMeasurePanel();
        }
        if (_showHelp) drawHelp();
        ImGui::Render();
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

        if (refined() && _snapshotPending) {
            const std::string path = *_snapshotPending;
            _snapshotPending.reset();
            try {
                writeSnapshot(path);
            } catch (const UserError& e) {
                if (_scripted) throw;
                status(e.message);
            }
        }
        if (_screenshotPending) {
            const std::string path = *_screenshotPending;
            _screenshotPending.reset();
            if (auto ok = io::writeRgbImage(path, readWindow(_fbWidth, _fbHeight)); !ok)
                throw UserError{ok.error()};
        }
        glfwSwapBuffers(_window);
    }

    /// Measurement points and their legs at their projected positions; hidden
    /// where the terrain is in front of them.
    void drawMarkers() {
        const auto& points = _measurement.points();
        if (points.empty()) return;
        const Camera cam = camera();
        const double sx = _fbWidth > 0 ? double(_winWidth) / _fbWidth : 1.0;
        ImDrawList* draw = ImGui::GetBackgroundDrawList();
        std::vector<std::optional<ImVec2>> screen;
        for (const MeasuredPoint& p : points) {
            const glm::dvec3 w = _world.worldFromGrid({p.grid.x, p.grid.y, p.elevation});
            const auto image = imagePointFromWorld(cam, w);
            std::optional<ImVec2> at;
            if (image && image->x >= 0 && image->y >= 0 && image->x < _fbWidth &&
                image->y < _fbHeight) {
                // Visible when the ray towards it hits nothing much nearer.
                const auto seen = pickImagePoint(_terrain, _world, cam, image->x, image->y);
                const double distance = glm::length(w - cam.position);
                const double seenDistance =
                    seen ? glm::length(exaggerated(*seen) - cam.position) : INFINITY;
                if (seenDistance >= distance * (1.0 - 1e-3) - 0.5)
                    at = ImVec2(float(image->x * sx), float(image->y * sx));
            }
            screen.push_back(at);
        }
        const ImU32 line = IM_COL32(255, 220, 40, 230);
        for (std::size_t k = 1; k < screen.size(); ++k)
            if (screen[k - 1] && screen[k]) draw->AddLine(*screen[k - 1], *screen[k], line, 2.0f);
        for (std::size_t k = 0; k < screen.size(); ++k) {
            if (!screen[k]) continue;
            draw->AddCircleFilled(*screen[k], 5.0f, IM_COL32(230, 40, 40, 255));
            draw->AddCircle(*screen[k], 5.0f, IM_COL32(255, 255, 255, 255), 0, 1.5f);
            const std::string label = std::to_string(k + 1);
            draw->AddText(ImVec2(screen[k]->x + 7, screen[k]->y - 16), IM_COL32(255, 255, 255, 255),
                          label.c_str());
        }
    }

    void drawMainPanel() {
        ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
        ImGui::SetNextWindowBgAlpha(0.78f);
        ImGui::Begin("terracast", nullptr,
                     ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
        const io::DatasetInfo& info = _dataset.info();
        ImGui::Text("%s  %dx%d  %s", std::filesystem::path(info.sources.front()).filename().c_str(),
                    info.width, info.height, info.hasCrs ? info.crsName.c_str() : "no CRS");
        const double fps =
            _frameTimes.size() > 1
                ? double(_frameTimes.size() - 1) /
                      std::chrono::duration<double>(_frameTimes.back() - _frameTimes.front())
                          .count()
                : 0.0;
        if (_shown) {
            const FrameStats& s = _shown->stats;
            ImGui::Text("%.1f frames/s  %dx%d%s  %s", fps, _shown->job.width, _shown->job.height,
                        refined() ? "" : " (moving)", toString(_worker.activeMode()));
            ImGui::Text("GPU pass %.1f ms  wait %.1f  CPU cast %.1f  shade %.1f ms", s.gpuMs,
                        s.waitMs, s.castMs, _shown->shadeMs);
            ImGui::Text("cells/ray %.2f  sky %.0f %%  boxes %zu", s.cellsPerRay(),
                        100.0 * s.skyFraction(), s.boxes);
        } else {
            ImGui::Text("casting the first frame...");
        }
        const GeodeticPose& p = _controls.pose();
        ImGui::Separator();
        ImGui::Text("lat %.6f  lon %.6f  height %.1f m (%.1f above ground)", p.latDeg, p.lonDeg,
                    p.heightMeters, _controls.heightAboveTerrainMeters());
        ImGui::Text("heading %.1f  pitch %.1f  fov %.1f", p.headingDeg, p.pitchDeg,
                    _controls.fovYDeg());
        if (ImGui::Button("Copy --camera (C)"))
            ImGui::SetClipboardText(cameraArgument(p, _controls.fovYDeg()).c_str());
        ImGui::SameLine();
        if (ImGui::Button("Save")) saveCamera(_cameraPath);
        ImGui::SameLine();
        if (ImGui::Button("Load")) loadCamera(_cameraPath);
        ImGui::SameLine();
        ImGui::SetNextItemWidth(160);
        ImGui::InputText("##camfile", _cameraPath, sizeof _cameraPath);
        ImGui::SetNextItemWidth(260);
        if (ImGui::InputTextWithHint("Fly to", "lat lon | DMS | UTM | MGRS", _flyToText,
                                     sizeof _flyToText, ImGuiInputTextFlags_EnterReturnsTrue))
            flyTo(_flyToText);
        if (!_flyToError.empty())
            ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "%s", _flyToError.c_str());
        if (ImGui::CollapsingHeader("Settings")) drawSettings();
        if (!_status.empty() && secondsSince(_statusTime) < 6.0)
            ImGui::TextColored(ImVec4(0.6f, 0.9f, 1, 1), "%s", _status.c_str());
        ImGui::TextDisabled("F1: controls");
        ImGui::End();
    }

    void drawSettings() {
        float exaggeration = float(_cast.exaggeration);
        ImGui::SliderFloat("exaggeration", &exaggeration, 0.5f, 10.0f, "%.2f");
        if (ImGui::IsItemDeactivatedAfterEdit()) setExaggeration(exaggeration);
        float az = float(_shade.sunAzimuth), alt = float(_shade.sunAltitude);
        if (ImGui::SliderFloat("sun azimuth", &az, 0.0f, 360.0f, "%.0f")) _shade.sunAzimuth = az;
        if (ImGui::SliderFloat("sun altitude", &alt, 0.0f, 90.0f, "%.0f")) _shade.sunAltitude = alt;
        ImGui::Checkbox("shadows", &_shade.shadows);
        if (!_imagery.layers().empty()) ImGui::Checkbox("imagery", &_shade.imagery);
        if (!_setup.shading.colorRamp.empty())
            ImGui::Checkbox("colour ramp file", &_shade.colorRamp);
        float fov = float(_controls.fovYDeg());
        if (ImGui::SliderFloat("fov", &fov, 10.0f, 100.0f, "%.0f")) _controls.setFov(fov);
        static const TraversalMode modes[] = {TraversalMode::Grid, TraversalMode::Pyramid,
                                              TraversalMode::Raster, TraversalMode::RasterPyramid};
        if (ImGui::BeginCombo("traversal", toString(_cast.mode))) {
            for (TraversalMode m : modes)
                if (ImGui::Selectable(toString(m), m == _cast.mode)) _cast.mode = m;
            ImGui::EndCombo();
        }
        if (usesStartDistances(_cast.mode)) {
            bool automatic = _cast.boxes.automatic;
            if (ImGui::Checkbox("auto box cut", &automatic)) _cast.boxes.automatic = automatic;
            if (!automatic) {
                ImGui::SliderInt("box level", &_boxLevel, 0,
                                 std::max(0, _terrain.pyramid.topLevel()));
                if (ImGui::IsItemDeactivatedAfterEdit()) _cast.boxes.level = _boxLevel;
            }
        }
        const std::string gpu = _worker.gpuSummary();
        if (!gpu.empty()) ImGui::TextDisabled("%s", gpu.c_str());
    }

    void drawReadout() {
        if (_hoverDirty) {
            _hover = _cursorX >= 0 && _cursorX < _winWidth && _cursorY >= 0 && _cursorY < _winHeight
                         ? pickAt(_cursorX, _cursorY)
                         : std::nullopt;
            if (_hover) _hoverReadout = surfaceReadout(_terrain, _world, *_hover);
            _hoverDirty = false;
        }
        if (!_hover) return;
        const SurfacePoint& s = *_hover;
        ImGui::SetNextWindowPos(ImVec2(8, float(_winHeight) - 8), ImGuiCond_Always, ImVec2(0, 1));
        ImGui::SetNextWindowBgAlpha(0.7f);
        ImGui::Begin("cursor", nullptr,
                     ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                         ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoFocusOnAppearing |
                         ImGuiWindowFlags_NoInputs);
        const std::string& unit = _dataset.info().heightUnit;
        if (_dataset.geo().isGeographic()) {
            const CoordinateText t = formatCoordinate(s.latDeg, s.lonDeg);
            ImGui::Text("%s   %s", t.decimal.c_str(), t.dms.c_str());
            ImGui::Text("UTM %s   MGRS %s", t.utm.c_str(), t.mgrs.c_str());
        }
        ImGui::Text("CRS x %.3f  y %.3f", s.crs.x, s.crs.y);
        const SurfaceReadout& r = _hoverReadout;
        ImGui::Text("elevation %.2f %s (surface)   nearest sample (%d, %d) %.2f %s", s.elevation,
                    unit.c_str(), r.sampleI, r.sampleJ, r.sampleHeight, unit.c_str());
        ImGui::Text("slope %.1f deg   aspect %.0f deg (%s)   distance %s", r.slopeDeg, r.aspectDeg,
                    compassPoint(r.aspectDeg), formatDistance(s.distanceMeters).c_str());
        ImGui::End();
    }

    void drawMeasurePanel() {
        const auto& points = _measurement.points();
        if (points.empty()) return;
        ImGui::SetNextWindowPos(ImVec2(float(_winWidth) - 8, float(_winHeight) - 8),
                                ImGuiCond_Always, ImVec2(1, 1));
        ImGui::SetNextWindowBgAlpha(0.8f);
        ImGui::Begin("measure", nullptr,
                     ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
        const std::string& unit = _dataset.info().heightUnit;
        for (std::size_t k = 0; k < points.size(); ++k) {
            const MeasuredPoint& p = points[k];
            ImGui::Text("%zu  %.6f, %.6f  %.1f %s", k + 1, p.latDeg, p.lonDeg, p.elevation,
                        unit.c_str());
            if (k > 0) {
                const MeasuredSegment& s = _measurement.segments()[k - 1];
                ImGui::TextDisabled("   %s at %.1f deg, slant %s, dh %+.1f %s",
                                    formatDistance(s.geodesicMeters).c_str(), s.azimuthDeg,
                                    formatDistance(s.slantMeters).c_str(), s.heightDifference,
                                    unit.c_str());
            }
        }
        if (points.size() > 1) {
            ImGui::Text("total %s (geodesic, WGS84)",
                        formatDistance(_measurement.totalGeodesicMeters()).c_str());
            if (!_profilePlot.empty()) {
                float lo = INFINITY, hi = -INFINITY;
                for (float h : _profilePlot)
                    if (!std::isnan(h)) lo = std::min(lo, h), hi = std::max(hi, h);
                char overlay[96];
                std::snprintf(overlay, sizeof overlay, "%.0f..%.0f %s over %s", lo, hi,
                              unit.c_str(), formatDistance(_profile.back().distanceMeters).c_str());
                ImGui::PlotLines("##profile", _profilePlot.data(), int(_profilePlot.size()), 0,
                                 overlay, lo, hi + 1e-3f, ImVec2(300, 90));
            }
        }
        if (ImGui::Button("Undo")) {
            _measurement.undo();
            measurementChanged();
        }
        ImGui::SameLine();
        if (ImGui::Button("Clear")) {
            _measurement.clear();
            measurementChanged();
        }
        ImGui::SameLine();
        if (ImGui::Button("Copy")) ImGui::SetClipboardText(_measurement.text().c_str());
        ImGui::SameLine();
        if (ImGui::Button("CSV")) saveProfile(_profilePath);
        ImGui::SameLine();
        ImGui::SetNextItemWidth(110);
        ImGui::InputText("##csv", _profilePath, sizeof _profilePath);
        ImGui::End();
    }

    void saveProfile(const std::string& path) {
        try {
            writeText(path, profileCsv(_profile), "the profile");
            status("wrote " + path);
        } catch (const UserError& e) {
            if (_scripted) throw;
            status(e.message);
        }
    }

    void drawHelp() {
        ImGui::SetNextWindowPos(ImVec2(0.5f * float(_winWidth), 0.5f * float(_winHeight)),
                                ImGuiCond_Always, ImVec2(0.5f, 0.5f));
        ImGui::SetNextWindowBgAlpha(0.9f);
        ImGui::Begin("controls (F1 or ? to close)", &_showHelp,
                     ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
        static const char* lines[][2] = {
            {"left drag", "orbit about the terrain point under the cursor"},
            {"right / middle drag", "pan (the grabbed point follows the cursor)"},
            {"wheel, PageUp/PageDown", "zoom towards the cursor / the view centre"},
            {"shift + left drag, arrows", "heading and tilt in place"},
            {"W A S D, Q E", "fly (speed follows the height above ground)"},
            {"F", "fly mode: left drag looks around"},
            {"left click", "place a measurement point"},
            {"Backspace / Ctrl+Z", "remove the last point"},
            {"Delete / Escape", "clear the points"},
            {"Ctrl+C", "copy the measurements"},
            {"C", "copy the camera as a --camera argument"},
            {"Ctrl+S / Ctrl+L", "save / load the camera file named in the panel"},
            {"F12 or P", "snapshot: PNG + .georef.tif + .camera.json"},
            {"Home", "reset the view"},
            {"H", "hide / show the panels"},
            {"F1 or ?", "this help"},
        };
        if (ImGui::BeginTable("keys", 2)) {
            for (const auto& l : lines) {
                ImGui::TableNextRow();
                ImGui::TableNextColumn();
                ImGui::TextUnformatted(l[0]);
                ImGui::TableNextColumn();
                ImGui::TextUnformatted(l[1]);
            }
            ImGui::EndTable();
        }
        ImGui::End();
    }

    void status(const std::string& message) {
        _status = message;
        _statusTime = Clock::now();
        if (_scripted) std::fprintf(stderr, "view: %s\n", message.c_str());
    }

    // ---- scripts -----------------------------------------------------------------

    /// Expands the next script step into actions.
    void expand(const ScriptStep& s) {
        using K = ScriptStep::Kind;
        auto push = [&](Action a) {
            a.step = s;
            _actions.push_back(a);
        };
        const int mods = (s.shift ? GLFW_MOD_SHIFT : 0) | (s.ctrl ? GLFW_MOD_CONTROL : 0);
        switch (s.kind) {
            case K::Move:
                push({Action::Kind::Move, s.numbers[0], s.numbers[1], 0, 0, true, {}});
                break;
            case K::Click:
                push({Action::Kind::Move, s.numbers[0], s.numbers[1], 0, 0, false, {}});
                push({Action::Kind::Press, 0, 0, GLFW_MOUSE_BUTTON_LEFT, mods, false, {}});
                push({Action::Kind::Release, 0, 0, GLFW_MOUSE_BUTTON_LEFT, mods, true, {}});
                break;
            case K::Drag: {
                const int button = s.text == "left"    ? GLFW_MOUSE_BUTTON_LEFT
                                   : s.text == "right" ? GLFW_MOUSE_BUTTON_RIGHT
                                                       : GLFW_MOUSE_BUTTON_MIDDLE;
                const int steps = s.numbers.size() > 4 ? int(s.numbers[4]) : 10;
                push({Action::Kind::Move, s.numbers[0], s.numbers[1], 0, 0, false, {}});
                push({Action::Kind::Press, 0, 0, button, mods, true, {}});
                for (int k = 1; k <= steps; ++k) {
                    const double u = double(k) / steps;
                    push({Action::Kind::Move,
                          s.numbers[0] + u * (s.numbers[2] - s.numbers[0]),
                          s.numbers[1] + u * (s.numbers[3] - s.numbers[1]),
                          0,
                          0,
                          true,
                          {}});
                }
                push({Action::Kind::Release, 0, 0, button, mods, true, {}});
                break;
            }
            case K::Scroll:
                push({Action::Kind::Move, s.numbers[0], s.numbers[1], 0, 0, false, {}});
                push({Action::Kind::Scroll, s.numbers[2], 0, 0, 0, true, {}});
                break;
            case K::Key:
                push({Action::Kind::Key, 0, 0, glfwKeyFromName(s.text), mods, true, {}});
                break;
            case K::Hold: {
                const int ticks = int(std::lround(s.numbers[0] * 30.0));
                for (int k = 0; k < ticks; ++k)
                    push({Action::Kind::FlyTick,
                          1.0 / 30.0,
                          0,
                          glfwKeyFromName(s.text),
                          0,
                          true,
                          {}});
                break;
            }
            case K::Wait:
                push({Action::Kind::WaitUntil, s.numbers[0], 0, 0, 0, true, {}});
                break;
            case K::WaitRefined:
                push({Action::Kind::WaitRefined, 0, 0, 0, 0, true, {}});
                break;
            case K::Export:
                // The snapshot needs the refined frame of this view.
                push({Action::Kind::WaitRefined, 0, 0, 0, 0, true, {}});
                push({Action::Kind::Step, 0, 0, 0, 0, true, {}});
                break;
            case K::Size:
                push({Action::Kind::Step, 0, 0, 0, 0, true, {}});
                push({Action::Kind::WaitWindow, s.numbers[0], s.numbers[1], 0, 0, true, {}});
                break;
            default:
                push({Action::Kind::Step, 0, 0, 0, 0, true, {}});
                break;
        }
    }

    void runScript() {
        for (;;) {
            if (_actions.empty()) {
                if (_nextStep == _script.size()) {
                    _quit = true;
                    return;
                }
                expand(_script[_nextStep++]);
                continue;
            }
            Action& a = _actions.front();
            if (!perform(a)) return;  // waiting: try again next frame
            const bool endFrame = a.consumesFrame;
            _actions.pop_front();
            if (endFrame || _quit) return;
        }
    }

    [[noreturn]] void scriptError(const ScriptStep& s, const std::string& what) const {
        throw UserError{_setup.script + ":" + std::to_string(s.line) + ": " + what};
    }

    /// Runs one action; false while it waits.
    bool perform(Action& a) {
        switch (a.kind) {
            case Action::Kind::Move:
                onCursor(a.x, a.y);
                return true;
            case Action::Kind::Press:
                onButton(a.code, GLFW_PRESS, a.mods);
                return true;
            case Action::Kind::Release:
                onButton(a.code, GLFW_RELEASE, a.mods);
                return true;
            case Action::Kind::Scroll:
                onScroll(a.x);
                return true;
            case Action::Kind::Key:
                onKey(a.code, a.mods);
                return true;
            case Action::Kind::FlyTick: {
                const glm::dvec3 axes = flyAxes([&](int key) { return key == a.code; });
                if (axes == glm::dvec3(0.0))
                    onKey(a.code, 0);
                else
                    fly(axes, a.x);
                _flying = false;
                return true;
            }
            case Action::Kind::WaitUntil:
                if (!_waitStarted) {
                    _waitStarted = Clock::now();
                }
                if (secondsSince(*_waitStarted) < a.x) return false;
                _waitStarted.reset();
                return true;
            case Action::Kind::WaitRefined:
                if (!_waitStarted) _waitStarted = Clock::now();
                if (secondsSince(*_waitStarted) > 300.0)
                    scriptError(a.step, "no refined frame after 300 s");
                if (!refined() || interacting()) return false;
                _waitStarted.reset();
                return true;
            case Action::Kind::WaitWindow:
                if (!_waitStarted) _waitStarted = Clock::now();
                if (_winWidth == int(a.x) && _winHeight == int(a.y)) {
                    _waitStarted.reset();
                    return true;
                }
                if (secondsSince(*_waitStarted) > 10.0)
                    scriptError(a.step, "the window did not take the size " +
                                            std::to_string(int(a.x)) + "x" +
                                            std::to_string(int(a.y)));
                return false;
            case Action::Kind::Step:
                runStep(a.step);
                return true;
        }
        return true;
    }

    void runStep(const ScriptStep& s) {
        using K = ScriptStep::Kind;
        switch (s.kind) {
            case K::Size:
                glfwSetWindowSize(_window, int(s.numbers[0]), int(s.numbers[1]));
                break;
            case K::FlyTo:
                if (!flyTo(s.text)) scriptError(s, "fly-to: " + _flyToError);
                break;
            case K::Set:
                applySetting(s);
                break;
            case K::Screenshot:
                if (auto ok = io::checkImagePath(s.text); !ok) scriptError(s, ok.error());
                _screenshotPending = s.text;
                break;
            case K::Export:
                if (auto ok = io::checkImagePath(s.text); !ok) scriptError(s, ok.error());
                _snapshotPending = s.text;
                break;
            case K::SaveMeasurements:
                writeText(s.text, measurementJson().dump(2) + "\n", "the measurements");
                break;
            case K::SaveProfile:
                writeText(s.text, profileCsv(_profile), "the profile");
                break;
            case K::SaveCamera:
                saveCamera(s.text);
                break;
            case K::LoadCamera:
                loadCamera(s.text);
                break;
            case K::Quit:
                _quit = true;
                break;
            default:
                break;
        }
    }

    void applySetting(const ScriptStep& s) {
        auto number = [&](double lo, double hi) {
            const auto v = parseNumbers(s.value, "set " + s.text);
            if (v.size() != 1 || !(v[0] >= lo && v[0] <= hi))
                scriptError(s, "set " + s.text + ": expected a number in " + std::to_string(lo) +
                                   ".." + std::to_string(hi));
            return v[0];
        };
        auto flag = [&] {
            if (s.value != "on" && s.value != "off")
                scriptError(s, "set " + s.text + ": on or off");
            return s.value == "on";
        };
        try {
            if (s.text == "exaggeration")
                setExaggeration(number(0.1, 100));
            else if (s.text == "sun-azimuth")
                _shade.sunAzimuth = number(0, 360);
            else if (s.text == "sun-altitude")
                _shade.sunAltitude = number(0, 90);
            else if (s.text == "shadows")
                _shade.shadows = flag();
            else if (s.text == "imagery")
                _shade.imagery = flag();
            else if (s.text == "hud")
                _showHud = flag();
            else if (s.text == "fov")
                _controls.setFov(number(5, 120));
            else if (s.text == "traversal")
                _cast.mode = parseMode(s.value);
            else if (s.text == "boxes")
                _cast.boxes = parseBoxes(s.value);
            else
                scriptError(s, "set: unknown setting '" + s.text + "'");
        } catch (const UserError& e) {
            if (e.message.rfind(_setup.script, 0) == 0) throw;
            scriptError(s, e.message);
        }
    }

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
    GeodeticPose _animFrom, _animTo;
    Clock::time_point _animStart;
    double _animSeconds = 1;

    RenderWorker _worker;
    FrameTexture _texture;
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

}  // namespace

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
        Viewer viewer(s, dataset, imagery, home, context, std::move(script));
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
