// The viewer's window: the main loop, the frames asked of the render worker and
// shown, camera files, snapshots, the fly-to and the exaggeration. While the camera
// moves the worker casts at a reduced resolution and refines to full resolution
// when it stops.
#include "ViewerWindow.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

#include <GL/gl.h>

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <terracast/core/GeoCoordinates.h>
#include <terracast/core/Visibility.h>
#include <terracast/io/CameraFile.h>
#include <terracast/io/ImageOutput.h>
#include <terracast/io/LabelText.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/TextFile.h>
#include <terracast/io/ViewExport.h>

namespace terracast::app::viewer {

void writeText(const std::string& path, const std::string& text, const std::string& what) {
    if (auto ok = io::writeTextFile(path, text, what); !ok) throw UserError{ok.error()};
}

ViewerWindow::ViewerWindow(const ViewerSetup& setup, const io::Dataset& dataset,
                           const io::DrapedImagery& imagery, const ViewLabels* labels,
                           const GeodeticPose& home, gpu::GlContext& window,
                           std::vector<ScriptStep> script)
    : _setup(setup),
      _dataset(dataset),
      _imagery(imagery),
      _window(window.window()),
      _terrain(setup.view.terrain(dataset)),
      _world(dataset.world(_terrain)),
      _controls(_terrain, _world, home, setup.view.fovDeg),
      _script(std::move(script)),
      _scripted(!_setup.script.empty()),
      _worker(dataset, imagery, setup, labels) {
    _cast.exaggeration = setup.view.exaggeration;
    _cast.mode = setup.mode;
    _cast.boxes = setup.boxes;
    _shade.sunAzimuthDeg = setup.shading.sunAzimuthDeg;
    _shade.sunAltitudeDeg = setup.shading.sunAltitudeDeg;
    _shade.shadows = setup.shading.shadows;
    _shade.colorRamp = !setup.shading.colorRamp.empty();
    _shade.imagery = !imagery.layers().empty();
    _boxLevel = setup.boxes.level;
    std::snprintf(_cameraPath, sizeof _cameraPath, "view.camera.json");
    std::snprintf(_profilePath, sizeof _profilePath, "profile.csv");
    glfwSetWindowUserPointer(_window, this);
    installCallbacks();
}

void ViewerWindow::run() {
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

void ViewerWindow::measurementChanged() {
    _clicks.resize(std::min(_clicks.size(), _measurement.points().size()));
    _profile = elevationProfile(_terrain, _dataset.geo(), _measurement.points());
    _profilePlot.clear();
    for (const ProfileSample& p : _profile)
        _profilePlot.push_back(std::isnan(p.elevation) ? NAN : float(p.elevation));
    _lineOfSight.reset();
    const auto& points = _measurement.points();
    if (points.size() >= 2) {
        Terrain real = _terrain;  // sight lines are real geometry
        real.frame.exaggeration = 1.0;
        const World world = _dataset.world(real);
        const auto a = pointAboveGround(real, world, points[points.size() - 2].grid,
                                        _setup.observerHeightMeters);
        const auto b = pointAboveGround(real, world, points.back().grid, 0.0);
        if (a && b && glm::length(*b - *a) > 1e-3) {
            const HoleTiles holes(real.heights);
            const SightLine line(real, holes, world, *a, *b);
            TraversalStats stats;
            const auto hit = line.obstruction(stats);
            LineOfSight los;
            los.visible = !hit;
            los.obstructionMeters = hit ? hit->distanceMeters : 0.0;
            los.clearanceMeters = sightClearance(line.profile(), line.lengthMeters()).meters;
            _lineOfSight = los;
        }
    }
}

void ViewerWindow::toggleObserver() {
    const auto& points = _measurement.points();
    if (_shade.observerGrid && (points.empty() || *_shade.observerGrid == points.back().grid)) {
        _shade.observerGrid.reset();
        status("viewshed overlay off");
        return;
    }
    if (points.empty()) {
        status("observer: click a point first (the overlay shows what it sees)");
        return;
    }
    _shade.observerGrid = points.back().grid;
    char text[128];
    std::snprintf(text, sizeof text, "viewshed overlay: what an eye %g m above the last point sees",
                  _setup.observerHeightMeters);
    status(text);
}

void ViewerWindow::toggleLabels() {
    if (!_setup.labels.any()) {
        status("labels: none to show (view --labels FILE or --peaks PROMINENCE)");
        return;
    }
    _shade.labels = !_shade.labels;
    status(_shade.labels ? "labels on" : "labels off");
}

Json ViewerWindow::measurementJson() const {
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
    if (_lineOfSight) {
        Json los;
        los["visible"] = _lineOfSight->visible;
        if (std::isfinite(_lineOfSight->clearanceMeters))
            los["clearance_m"] = _lineOfSight->clearanceMeters;
        if (!_lineOfSight->visible) los["obstruction_m"] = _lineOfSight->obstructionMeters;
        out["line_of_sight"] = los;
    }
    return out;
}

void ViewerWindow::saveCamera(const std::string& path) {
    try {
        orUserError(
            io::writeCameraFile(path, io::cameraRecord(_dataset, _terrain, _controls.pose(),
                                                       _controls.fovYDeg(), _fbWidth, _fbHeight)));
        status("wrote " + path);
    } catch (const UserError& e) {
        if (_scripted) throw;
        status(e.message);
    }
}

void ViewerWindow::loadCamera(const std::string& path) {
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

std::string ViewerWindow::snapshotName() {
    const std::time_t now = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof buf, "terracast_%Y%m%d_%H%M%S.png", std::localtime(&now));
    return buf;
}

void ViewerWindow::writeSnapshot(const std::string& path) {
    const Frame& f = *_shown;
    const Terrain terrain = _dataset.terrain(f.job.cast.exaggeration, _setup.view.earth.model());
    io::OutputSet outputs;  // the image, its .georef.tif and .camera.json: all or none
    // The snapshot shows what the window shows: the measured points and their legs.
    RgbImage image = f.image;
    if (!_measurement.points().empty()) {
        const auto font = io::defaultLabelFont(14);
        if (!font) throw UserError{font.error()};
        orUserError(io::drawMeasureMarkers(image, markerImagePoints(f.camera), font.value()));
    }
    orUserError(io::stageViewImage(outputs, path, _dataset, terrain, f.job.pose, f.camera, image,
                                   toString(_worker.activeMode())));
    orUserError(
        io::stageViewGeoref(outputs, path, _dataset, terrain, f.job.pose, f.camera, f.hits));
    orUserError(io::commitView(outputs));
    status("wrote " + path + " (+ .georef.tif, .camera.json)");
}

bool ViewerWindow::flyTo(const std::string& text) {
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
    _flight = CameraFlight::towards(_world, _controls.pose(), target->latDeg, target->lonDeg,
                                    *ground, _controls.heightAboveTerrainMeters());
    _flightStart = Clock::now();
    _animating = true;
    return true;
}

void ViewerWindow::animate() {
    if (!_animating) return;
    const double elapsed = secondsSince(_flightStart);
    if (_flight.arrived(elapsed)) _animating = false;
    _controls.setPose(_flight.at(elapsed));
    _lastMotion = Clock::now();
    _hoverDirty = true;
}

void ViewerWindow::setExaggeration(double e) {
    e = std::clamp(e, 0.1, 100.0);
    _cast.exaggeration = e;
    const GeodeticPose pose = _controls.pose();
    _terrain = _dataset.terrain(e, _setup.view.earth.model());  // the controls see
    _world = _dataset.world(_terrain);                          // the new frame
    _controls.setPose(pose);
    _hoverDirty = true;
}

bool ViewerWindow::interacting() const {
    return _button >= 0 || _animating || _flying || secondsSince(_lastMotion) < 0.15;
}

void ViewerWindow::requestFrame() {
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
    job.scale = double(job.width) / _fbWidth;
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

bool ViewerWindow::samePose(const GeodeticPose& a, const GeodeticPose& b) {
    return a.latDeg == b.latDeg && a.lonDeg == b.lonDeg && a.heightMeters == b.heightMeters &&
           a.headingDeg == b.headingDeg && a.pitchDeg == b.pitchDeg && a.rollDeg == b.rollDeg;
}

void ViewerWindow::takeFrame() {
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

bool ViewerWindow::refined() const {
    return _shown && _shown->job.full && !_animating && _requested &&
           _shown->job.id == _requested->id && _shown->job.width == _fbWidth &&
           _shown->job.height == _fbHeight;
}

void ViewerWindow::drawFrame() {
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
        if (auto ok = io::writeRgbImage(path, gpu::readWindow(_fbWidth, _fbHeight)); !ok)
            throw UserError{ok.error()};
    }
    glfwSwapBuffers(_window);
}

void ViewerWindow::status(const std::string& message) {
    _status = message;
    _statusTime = Clock::now();
    if (_scripted) std::fprintf(stderr, "view: %s\n", message.c_str());
}
}  // namespace terracast::app::viewer
