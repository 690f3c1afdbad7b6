#include "ViewerScript.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <GLFW/glfw3.h>

#include <terracast/io/InputFile.h>

namespace terracast::app {

namespace {

using Kind = ScriptStep::Kind;

/// How each command reads: its kind, how many numbers, whether a word comes
/// before them (a button) or after them (a key name), and whether the rest of the
/// line is one text argument.
struct Grammar {
    Kind kind;
    int minNumbers;
    int maxNumbers;
    enum class Word { None, Button, KeyFirst, SettingFirst, RestOfLine } word;
};

const std::map<std::string, Grammar>& grammar() {
    using W = Grammar::Word;
    static const std::map<std::string, Grammar> g{
        {"size", {Kind::Size, 2, 2, W::None}},
        {"move", {Kind::Move, 2, 2, W::None}},
        {"drag", {Kind::Drag, 4, 5, W::Button}},
        {"scroll", {Kind::Scroll, 3, 3, W::None}},
        {"click", {Kind::Click, 2, 2, W::None}},
        {"key", {Kind::Key, 0, 0, W::KeyFirst}},
        {"hold", {Kind::Hold, 1, 1, W::KeyFirst}},
        {"fly-to", {Kind::FlyTo, 0, 0, W::RestOfLine}},
        {"set", {Kind::Set, 0, 0, W::SettingFirst}},
        {"wait", {Kind::Wait, 1, 1, W::None}},
        {"wait-refined", {Kind::WaitRefined, 0, 0, W::None}},
        {"screenshot", {Kind::Screenshot, 0, 0, W::RestOfLine}},
        {"export", {Kind::Export, 0, 0, W::RestOfLine}},
        {"save-measurements", {Kind::SaveMeasurements, 0, 0, W::RestOfLine}},
        {"save-profile", {Kind::SaveProfile, 0, 0, W::RestOfLine}},
        {"save-camera", {Kind::SaveCamera, 0, 0, W::RestOfLine}},
        {"load-camera", {Kind::LoadCamera, 0, 0, W::RestOfLine}},
        {"quit", {Kind::Quit, 0, 0, W::None}},
    };
    return g;
}

std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(" \t\r");
    if (a == std::string::npos) return {};
    const auto b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
}

bool parseNumber(const std::string& word, double& out) {
    const char* end = word.data() + word.size();
    const auto [ptr, ec] = std::from_chars(word.data(), end, out);
    return ec == std::errc() && ptr == end && std::isfinite(out);
}

/// Limits that keep a script from asking for absurd work: window sizes a GPU
/// can allocate, positions near the window, bounded waits and steps.
constexpr double kMaxWindow = 8192;
constexpr double kMaxPosition = 1e5;
constexpr double kMaxSeconds = 600;
constexpr double kMaxSteps = 10000;
constexpr double kMaxScroll = 1000;

std::string checkRanges(const std::string& command, const ScriptStep& s) {
    const auto& n = s.numbers;
    auto bad = [&](const std::string& what) { return command + ": " + what; };
    switch (s.kind) {
        case Kind::Size:
            for (double v : n)
                if (v < 16 || v > kMaxWindow || v != std::floor(v))
                    return bad("window size must be whole numbers in 16.." +
                               std::to_string(int(kMaxWindow)));
            break;
        case Kind::Move:
        case Kind::Click:
        case Kind::Scroll:
        case Kind::Drag:
            for (std::size_t k = 0;
                 k < std::min<std::size_t>(n.size(), s.kind == Kind::Drag ? 4 : 2); ++k)
                if (std::abs(n[k]) > kMaxPosition) return bad("position out of range");
            if (s.kind == Kind::Drag && n.size() == 5 &&
                (n[4] < 1 || n[4] > kMaxSteps || n[4] != std::floor(n[4])))
                return bad("STEPS must be a whole number in 1.." + std::to_string(int(kMaxSteps)));
            if (s.kind == Kind::Scroll && (std::abs(n[2]) > kMaxScroll || n[2] == 0))
                return bad("CLICKS must be non-zero, at most 1000 either way");
            break;
        case Kind::Hold:
        case Kind::Wait:
            if (n[0] < 0 || n[0] > kMaxSeconds)
                return bad("SECONDS must be in 0.." + std::to_string(int(kMaxSeconds)));
            break;
        default:
            break;
    }
    return {};
}

}  // namespace

int glfwKeyFromName(const std::string& name) {
    if (name.size() == 1) {
        const char c = char(std::toupper(static_cast<unsigned char>(name[0])));
        if (c >= 'A' && c <= 'Z') return GLFW_KEY_A + (c - 'A');
        if (c >= '0' && c <= '9') return GLFW_KEY_0 + (c - '0');
        if (c == '/' || c == '?') return GLFW_KEY_SLASH;
    }
    static const std::map<std::string, int> named{
        {"home", GLFW_KEY_HOME},
        {"end", GLFW_KEY_END},
        {"escape", GLFW_KEY_ESCAPE},
        {"enter", GLFW_KEY_ENTER},
        {"backspace", GLFW_KEY_BACKSPACE},
        {"delete", GLFW_KEY_DELETE},
        {"tab", GLFW_KEY_TAB},
        {"left", GLFW_KEY_LEFT},
        {"right", GLFW_KEY_RIGHT},
        {"up", GLFW_KEY_UP},
        {"down", GLFW_KEY_DOWN},
        {"pageup", GLFW_KEY_PAGE_UP},
        {"pagedown", GLFW_KEY_PAGE_DOWN},
        {"slash", GLFW_KEY_SLASH},
        {"space", GLFW_KEY_SPACE},
    };
    std::string lower;
    for (char c : name) lower += char(std::tolower(static_cast<unsigned char>(c)));
    if (const auto it = named.find(lower); it != named.end()) return it->second;
    if (lower.size() >= 2 && lower.size() <= 3 && lower[0] == 'f') {
        int k = 0;
        const auto [ptr, ec] = std::from_chars(lower.data() + 1, lower.data() + lower.size(), k);
        if (ec == std::errc() && ptr == lower.data() + lower.size() && k >= 1 && k <= 12)
            return GLFW_KEY_F1 + (k - 1);
    }
    return -1;
}

Result<std::vector<ScriptStep>> parseViewerScript(const std::string& text,
                                                  const std::string& name) {
    using Steps = std::vector<ScriptStep>;
    Steps steps;
    std::istringstream in(text);
    std::string raw;
    int lineNo = 0;
    while (std::getline(in, raw)) {
        ++lineNo;
        const std::string where = name + ":" + std::to_string(lineNo) + ": ";
        if (raw.find('\0') != std::string::npos)
            return Result<Steps>::failure(where + "not a text line (NUL byte)");
        // '#' starts a comment line, or ends a line of numbers; the text argument of
        // fly-to and the file commands is the rest of the line as written.
        std::string line = trim(raw);
        if (line.empty() || line[0] == '#') continue;
        std::istringstream words(line);
        std::string command;
        words >> command;
        const auto it = grammar().find(command);
        if (it == grammar().end())
            return Result<Steps>::failure(where + "unknown command '" + command + "'");
        const Grammar& g = it->second;
        ScriptStep step;
        step.kind = g.kind;
        step.line = lineNo;
        if (g.word == Grammar::Word::RestOfLine) {
            std::string rest;
            std::getline(words, rest);
            step.text = trim(rest);
            if (step.text.empty())
                return Result<Steps>::failure(where + command + ": expected " +
                                              (g.kind == Kind::FlyTo ? "a coordinate" : "a file"));
            steps.push_back(step);
            continue;
        }
        std::vector<std::string> args;
        for (std::string w; words >> w;) {
            if (w[0] == '#') break;
            args.push_back(w);
        }
        std::size_t k = 0;
        if (g.word == Grammar::Word::Button) {
            if (k >= args.size() ||
                (args[k] != "left" && args[k] != "right" && args[k] != "middle"))
                return Result<Steps>::failure(where + command +
                                              ": expected left, right or middle, got '" +
                                              (k < args.size() ? args[k] : "") + "'");
            step.text = args[k++];
        } else if (g.word == Grammar::Word::KeyFirst) {
            if (k >= args.size() || glfwKeyFromName(args[k]) < 0)
                return Result<Steps>::failure(where + command + ": unknown key '" +
                                              (k < args.size() ? args[k] : "") + "'");
            step.text = args[k++];
        } else if (g.word == Grammar::Word::SettingFirst) {
            if (args.size() != 2) return Result<Steps>::failure(where + "set: expected NAME VALUE");
            step.text = args[0];
            step.value = args[1];
            steps.push_back(step);
            continue;
        }
        for (; k < args.size(); ++k) {
            if (args[k] == "shift") {
                step.shift = true;
            } else if (args[k] == "ctrl") {
                step.ctrl = true;
            } else {
                double v = 0;
                if (!parseNumber(args[k], v))
                    return Result<Steps>::failure(where + command + ": '" + args[k] +
                                                  "' is not a number");
                if (step.shift || step.ctrl)
                    return Result<Steps>::failure(where + command +
                                                  ": numbers go before shift/ctrl");
                step.numbers.push_back(v);
            }
        }
        const int count = int(step.numbers.size());
        if (count < g.minNumbers || count > g.maxNumbers)
            return Result<Steps>::failure(
                where + command + ": expected " + std::to_string(g.minNumbers) +
                (g.maxNumbers != g.minNumbers ? "-" + std::to_string(g.maxNumbers) : "") +
                " numbers, got " + std::to_string(count));
        if (const std::string e = checkRanges(command, step); !e.empty())
            return Result<Steps>::failure(where + e);
        steps.push_back(step);
    }
    return steps;
}

Result<std::vector<ScriptStep>> readViewerScript(const std::string& path) {
    // A regular file of at most io::kMaxTextInputBytes: never a FIFO or /dev/zero.
    auto text = io::readTextInput(path, "a viewer script");
    if (!text) return Result<std::vector<ScriptStep>>::failure(text.error());
    return parseViewerScript(text.value(), path);
}

}  // namespace terracast::app
