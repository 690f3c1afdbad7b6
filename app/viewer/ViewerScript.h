#pragma once
// `terracast view --script FILE`: input events replayed through the viewer's own
// handlers, so the viewer can be driven and checked without a person (CI runs it
// under Xvfb). One step per line; '#' starts a comment. Positions are window
// coordinates (screen coordinates from the top-left, as GLFW reports the cursor).
//
//   size W H                     resize the window
//   move X Y                     move the cursor (hover readout)
//   drag left|right|middle X0 Y0 X1 Y1 [STEPS] [shift] [ctrl]
//                                press at (X0, Y0), move in STEPS frames (default 10), release
//   scroll X Y CLICKS            wheel at (X, Y); positive zooms in
//   click X Y [shift] [ctrl]     left click (places a measurement point)
//   key NAME [shift] [ctrl]      press and release a key: a letter, a digit, Home, End,
//                                Escape, Enter, Backspace, Delete, Tab, Left, Right, Up,
//                                Down, PageUp, PageDown, F1..F12, Slash
//   hold NAME SECONDS            hold a key for SECONDS of simulated time (fly: W A S D Q E),
//                                in steps of 1/30 s, one per frame
//   fly-to TEXT                  what typing TEXT into the fly-to box and Enter does
//   set NAME VALUE               a setting: exaggeration, sun-azimuth, sun-altitude,
//                                shadows on|off, imagery on|off, traversal MODE, boxes auto|N,
//                                fov DEG, hud on|off
//   wait SECONDS                 let time pass (animations run)
//   wait-refined                 wait until the full-resolution frame of the current view is shown
//   screenshot FILE              the window as it looks (image + HUD), PNG/JPEG/TIFF
//   export FILE                  what the snapshot key writes: the view at full resolution with
//                                FILE.georef.tif and FILE.camera.json beside it
//   save-measurements FILE       the measurement panel as JSON
//   save-profile FILE            the elevation profile as CSV
//   save-camera FILE             the camera file of the current view
//   load-camera FILE             a camera file (the render --camera-file form)
//   quit                         close the viewer (also the end of the script)

#include <string>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::app {

/// One parsed script line.
struct ScriptStep {
    enum class Kind {
        Size,
        Move,
        Drag,
        Scroll,
        Click,
        Key,
        Hold,
        FlyTo,
        Set,
        Wait,
        WaitRefined,
        Screenshot,
        Export,
        SaveMeasurements,
        SaveProfile,
        SaveCamera,
        LoadCamera,
        Quit,
    };
    Kind kind = Kind::Quit;
    int line = 0;                 ///< 1-based line in the script file
    std::vector<double> numbers;  ///< positions, counts, seconds, in the order written
    std::string text;             ///< button, key, file, fly-to text or setting name
    std::string value;            ///< setting value
    bool shift = false;
    bool ctrl = false;
};

/// Parses a script's text; `name` (the file) prefixes every error:
/// "view.script:7: drag: expected left, right or middle, got 'up'". Never throws.
Result<std::vector<ScriptStep>> parseViewerScript(const std::string& text, const std::string& name);

/// Reads and parses a script file (errors name the file).
Result<std::vector<ScriptStep>> readViewerScript(const std::string& path);

/// The GLFW key code for a key name of the script (see above), or -1.
int glfwKeyFromName(const std::string& name);

}  // namespace terracast::app
