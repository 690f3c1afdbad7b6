// The viewer's --script replay: each step of the script (ViewerScript.h) expands
// into primitive actions that go through the same input paths as the mouse and
// keys, one frame's worth at a time; waits hold the script until the view is ready.
#include "ViewerWindow.h"

#include <cmath>

#include <terracast/io/ImageOutput.h>

namespace terracast::app::viewer {

void ViewerWindow::expand(const ScriptStep& s) {
    using K = ScriptStep::Kind;
    using A = Action::Kind;
    auto push = [&](const Action& a) { _actions.push_back(a); };
    const int mods = (s.shift ? GLFW_MOD_SHIFT : 0) | (s.ctrl ? GLFW_MOD_CONTROL : 0);
    auto move = [&](double x, double y, bool endsFrame) {
        push({.kind = A::Move, .cursorX = x, .cursorY = y, .endsFrame = endsFrame, .step = s});
    };
    auto button = [&](A kind, int which, bool endsFrame) {
        push({.kind = kind, .button = which, .mods = mods, .endsFrame = endsFrame, .step = s});
    };
    switch (s.kind) {
        case K::Move:
            move(s.numbers[0], s.numbers[1], true);
            break;
        case K::Click:
            move(s.numbers[0], s.numbers[1], false);
            button(A::Press, GLFW_MOUSE_BUTTON_LEFT, false);
            button(A::Release, GLFW_MOUSE_BUTTON_LEFT, true);
            break;
        case K::Drag: {
            const int which = s.text == "left"    ? GLFW_MOUSE_BUTTON_LEFT
                              : s.text == "right" ? GLFW_MOUSE_BUTTON_RIGHT
                                                  : GLFW_MOUSE_BUTTON_MIDDLE;
            const int steps = s.numbers.size() > 4 ? int(s.numbers[4]) : 10;
            move(s.numbers[0], s.numbers[1], false);
            button(A::Press, which, true);
            for (int k = 1; k <= steps; ++k) {
                const double u = double(k) / steps;
                move(s.numbers[0] + u * (s.numbers[2] - s.numbers[0]),
                     s.numbers[1] + u * (s.numbers[3] - s.numbers[1]), true);
            }
            button(A::Release, which, true);
            break;
        }
        case K::Scroll:
            move(s.numbers[0], s.numbers[1], false);
            push({.kind = A::Scroll, .scrollClicks = s.numbers[2], .endsFrame = true, .step = s});
            break;
        case K::Key:
            push({.kind = A::Key,
                  .key = glfwKeyFromName(s.text),
                  .mods = mods,
                  .endsFrame = true,
                  .step = s});
            break;
        case K::Hold: {
            const int ticks = int(std::lround(s.numbers[0] * 30.0));
            for (int k = 0; k < ticks; ++k)
                push({.kind = A::FlyTick,
                      .seconds = 1.0 / 30.0,
                      .key = glfwKeyFromName(s.text),
                      .endsFrame = true,
                      .step = s});
            break;
        }
        case K::Wait:
            push({.kind = A::WaitUntil, .seconds = s.numbers[0], .endsFrame = true, .step = s});
            break;
        case K::WaitRefined:
            push({.kind = A::WaitRefined, .endsFrame = true, .step = s});
            break;
        case K::Export:
            // The snapshot needs the refined frame of this view.
            push({.kind = A::WaitRefined, .endsFrame = true, .step = s});
            push({.kind = A::Step, .endsFrame = true, .step = s});
            break;
        case K::Size:
            push({.kind = A::Step, .endsFrame = true, .step = s});
            push({.kind = A::WaitWindow,
                  .windowWidth = int(s.numbers[0]),
                  .windowHeight = int(s.numbers[1]),
                  .endsFrame = true,
                  .step = s});
            break;
        default:
            push({.kind = A::Step, .endsFrame = true, .step = s});
            break;
    }
}

void ViewerWindow::runScript() {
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
        const bool endFrame = a.endsFrame;
        _actions.pop_front();
        if (endFrame || _quit) return;
    }
}

void ViewerWindow::scriptError(const ScriptStep& s, const std::string& what) const {
    throw UserError{_setup.script + ":" + std::to_string(s.line) + ": " + what};
}

bool ViewerWindow::perform(Action& a) {
    switch (a.kind) {
        case Action::Kind::Move:
            onCursor(a.cursorX, a.cursorY);
            return true;
        case Action::Kind::Press:
            onButton(a.button, GLFW_PRESS, a.mods);
            return true;
        case Action::Kind::Release:
            onButton(a.button, GLFW_RELEASE, a.mods);
            return true;
        case Action::Kind::Scroll:
            onScroll(a.scrollClicks);
            return true;
        case Action::Kind::Key:
            onKey(a.key, a.mods);
            return true;
        case Action::Kind::FlyTick: {
            const glm::dvec3 axes = flyAxes([&](int key) { return key == a.key; });
            if (axes == glm::dvec3(0.0))
                onKey(a.key, 0);
            else
                fly(axes, a.seconds);
            _flying = false;
            return true;
        }
        case Action::Kind::WaitUntil:
            if (!_waitStarted) {
                _waitStarted = Clock::now();
            }
            if (secondsSince(*_waitStarted) < a.seconds) return false;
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
            if (_winWidth == a.windowWidth && _winHeight == a.windowHeight) {
                _waitStarted.reset();
                return true;
            }
            if (secondsSince(*_waitStarted) > 10.0)
                scriptError(a.step, "the window did not take the size " +
                                        std::to_string(a.windowWidth) + "x" +
                                        std::to_string(a.windowHeight));
            return false;
        case Action::Kind::Step:
            runStep(a.step);
            return true;
    }
    return true;
}

void ViewerWindow::runStep(const ScriptStep& s) {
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

void ViewerWindow::applySetting(const ScriptStep& s) {
    auto number = [&](double lo, double hi) {
        const auto v = parseNumbers(s.value, "set " + s.text);
        if (v.size() != 1 || !(v[0] >= lo && v[0] <= hi))
            scriptError(s, "set " + s.text + ": expected a number in " + std::to_string(lo) + ".." +
                               std::to_string(hi));
        return v[0];
    };
    auto flag = [&] {
        if (s.value != "on" && s.value != "off") scriptError(s, "set " + s.text + ": on or off");
        return s.value == "on";
    };
    try {
        if (s.text == "exaggeration")
            setExaggeration(number(0.1, 100));
        else if (s.text == "sun-azimuth")
            _shade.sunAzimuthDeg = number(0, 360);
        else if (s.text == "sun-altitude")
            _shade.sunAltitudeDeg = number(0, 90);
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
}  // namespace terracast::app::viewer
