// The viewer's input: GLFW callbacks and scripted actions both come here; mouse
// drags orbit, pan and look, the wheel zooms, keys fly and toggle, a click places a
// measurement point.
#include "ViewerWindow.h"

#include <algorithm>
#include <cmath>

#include <imgui.h>

namespace terracast::app::viewer {

void ViewerWindow::installCallbacks() {
    // Installed before ImGui's backend, which chains to them.
    glfwSetCursorPosCallback(_window, [](GLFWwindow* w, double x, double y) {
        auto* v = static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w));
        if (!v->_scripted) v->onCursor(x, y);
    });
    glfwSetMouseButtonCallback(_window, [](GLFWwindow* w, int button, int action, int mods) {
        auto* v = static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w));
        if (v->_scripted) return;
        if (action == GLFW_PRESS && ImGui::GetIO().WantCaptureMouse) return;
        v->onButton(button, action, mods);
    });
    glfwSetScrollCallback(_window, [](GLFWwindow* w, double, double dy) {
        auto* v = static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w));
        if (v->_scripted || ImGui::GetIO().WantCaptureMouse) return;
        v->onScroll(dy);
    });
    glfwSetKeyCallback(_window, [](GLFWwindow* w, int key, int, int action, int mods) {
        auto* v = static_cast<ViewerWindow*>(glfwGetWindowUserPointer(w));
        if (v->_scripted || ImGui::GetIO().WantCaptureKeyboard) return;
        if (action == GLFW_PRESS || action == GLFW_REPEAT) v->onKey(key, mods);
    });
}

glm::dvec2 ViewerWindow::imagePoint(double x, double y) const {
    const double sx = _winWidth > 0 ? double(_fbWidth) / _winWidth : 1.0;
    const double sy = _winHeight > 0 ? double(_fbHeight) / _winHeight : 1.0;
    return {x * sx, y * sy};
}

std::pair<int, int> ViewerWindow::pixelAt(double x, double y) const {
    const glm::dvec2 p = imagePoint(x, y);
    return {std::clamp(int(std::floor(p.x)), 0, _fbWidth - 1),
            std::clamp(int(std::floor(p.y)), 0, _fbHeight - 1)};
}

std::optional<SurfacePoint> ViewerWindow::pickAt(double x, double y) const {
    const auto [px, py] = pixelAt(x, y);
    return pickImagePoint(_terrain, _world, camera(), px + 0.5, py + 0.5);
}

glm::dvec3 ViewerWindow::focusAt(double x, double y) const {
    if (const auto s = pickAt(x, y)) return exaggerated(*s);
    const Camera cam = camera();
    double distance = std::max(100.0, _controls.heightAboveTerrainMeters());
    if (const auto c = pickAt(0.5 * _winWidth, 0.5 * _winHeight))
        distance = glm::length(exaggerated(*c) - cam.position);
    const glm::dvec2 p = imagePoint(x, y);
    return cam.position + glm::normalize(cam.dirThrough(p.x, p.y)) * distance;
}

void ViewerWindow::onCursor(double x, double y) {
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
        _controls.look(90.0 * dx / std::max(1, _winWidth), -45.0 * dy / std::max(1, _winHeight));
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

void ViewerWindow::onButton(int button, int action, int mods) {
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

void ViewerWindow::onScroll(double clicks) {
    cancelAnimation();
    _controls.zoom(focusAt(_cursorX, _cursorY), std::pow(0.8, clicks));
    _lastMotion = Clock::now();
    _hoverDirty = true;
}

void ViewerWindow::onKey(int key, int mods) {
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
                const std::string camera = cameraArgument(_controls.pose(), _controls.fovYDeg());
                ImGui::SetClipboardText(camera.c_str());
                status("copied " + camera);
            }
            break;
        case GLFW_KEY_S:
            if (ctrl) saveCamera(_cameraPath);
            break;
        case GLFW_KEY_L:
            if (ctrl)
                loadCamera(_cameraPath);
            else
                toggleLabels();
            break;
        case GLFW_KEY_O:
            toggleObserver();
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

void ViewerWindow::onScrollAtCentre(double clicks) {
    const double x = _cursorX, y = _cursorY;
    _cursorX = 0.5 * _winWidth;
    _cursorY = 0.5 * _winHeight;
    onScroll(clicks);
    _cursorX = x;
    _cursorY = y;
}

void ViewerWindow::flyFromKeys(double dt) {
    if (ImGui::GetIO().WantCaptureKeyboard) {
        _flying = false;
        return;
    }
    fly(flyAxes([&](int key) { return glfwGetKey(_window, key) == GLFW_PRESS; }), dt);
}

void ViewerWindow::fly(glm::dvec3 axes, double dt) {
    _flying = axes != glm::dvec3(0.0);
    if (!_flying) return;
    cancelAnimation();
    _controls.fly(axes, dt);
    _lastMotion = Clock::now();
    _hoverDirty = true;
}

void ViewerWindow::placePoint(double x, double y) {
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
}  // namespace terracast::app::viewer
