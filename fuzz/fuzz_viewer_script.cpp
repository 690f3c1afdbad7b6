// libFuzzer target: viewer scripts (terracast view --script), parsed as a file's
// text. A failure must say where and why; a parsed step must be one the viewer can
// run (its numbers finite and in range, its key known).

#include <cmath>
#include <cstdint>
#include <string>

#include "../app/viewer/ViewerScript.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    const auto steps = terracast::app::parseViewerScript(text, "fuzz.script");
    if (!steps) {
        if (steps.error().rfind("fuzz.script:", 0) != 0) __builtin_trap();  // names the file
        return 0;
    }
    using Kind = terracast::app::ScriptStep::Kind;
    for (const auto& s : steps.value()) {
        for (double v : s.numbers)
            if (!std::isfinite(v) || std::abs(v) > 1e5) __builtin_trap();
        if ((s.kind == Kind::Key || s.kind == Kind::Hold) &&
            terracast::app::glfwKeyFromName(s.text) < 0)
            __builtin_trap();
        if (s.kind == Kind::Drag && s.numbers.size() < 4) __builtin_trap();
        if (s.line < 1) __builtin_trap();
    }
    return 0;
}
