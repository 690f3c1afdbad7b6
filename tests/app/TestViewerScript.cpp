#include <catch2/catch.hpp>

#include <GLFW/glfw3.h>

#include "../app/viewer/ViewerScript.h"

using terracast::app::glfwKeyFromName;
using terracast::app::parseViewerScript;
using Kind = terracast::app::ScriptStep::Kind;

TEST_CASE("ViewerScript: every command parses to its step", "[viewer][script]") {
    const auto steps = parseViewerScript(
        "# a comment\n"
        "size 960 540\n"
        "\n"
        "move 10 20\n"
        "drag left 1 2 3 4\n"
        "drag right 1 2 3 4 7 shift ctrl   # trailing comment\n"
        "scroll 5 6 -3\n"
        "click 7 8 shift\n"
        "key Home\n"
        "key f12 ctrl\n"
        "hold W 2.5\n"
        "fly-to 45°49'48\"N 6°51'36\"E\n"
        "set traversal raster+pyramid\n"
        "wait 0.5\n"
        "wait-refined\n"
        "screenshot out dir/shot.png\n"
        "export a.png\n"
        "save-measurements m.json\n"
        "save-profile p.csv\n"
        "save-camera c.json\n"
        "load-camera c.json\n"
        "quit\n",
        "s");
    REQUIRE(steps);
    const auto& s = steps.value();
    REQUIRE(s.size() == 20);
    CHECK(s[0].kind == Kind::Size);
    CHECK(s[0].line == 2);
    CHECK(s[0].numbers == std::vector<double>{960, 540});
    CHECK(s[2].kind == Kind::Drag);
    CHECK(s[2].text == "left");
    CHECK(s[3].numbers.size() == 5);
    CHECK(s[3].shift);
    CHECK(s[3].ctrl);
    CHECK(s[4].numbers[2] == -3);
    CHECK(s[5].shift);
    CHECK(!s[5].ctrl);
    CHECK(s[7].text == "f12");
    CHECK(s[8].numbers == std::vector<double>{2.5});
    CHECK(s[9].kind == Kind::FlyTo);
    CHECK(s[9].text == "45°49'48\"N 6°51'36\"E");
    CHECK(s[10].text == "traversal");
    CHECK(s[10].value == "raster+pyramid");
    CHECK(s[13].text == "out dir/shot.png");  // file names keep their spaces
    CHECK(s[19].kind == Kind::Quit);
}

TEST_CASE("ViewerScript: bad lines are one error naming the file, the line and the problem",
          "[viewer][script]") {
    const std::pair<const char*, const char*> cases[] = {
        {"jump 1 2", "unknown command 'jump'"},
        {"size 960", "size: expected 2 numbers, got 1"},
        {"size 10 10", "size: window size must be whole numbers in 16..8192"},
        {"size 1e9 540", "window size"},
        {"move 1 nan", "'nan' is not a number"},
        {"move 1 inf", "'inf' is not a number"},
        {"move 1 2e300", "position out of range"},
        {"drag up 1 2 3 4", "drag: expected left, right or middle, got 'up'"},
        {"drag left 1 2 3 4 0", "STEPS must be a whole number"},
        {"drag left 1 2 3", "drag: expected 4-5 numbers, got 3"},
        {"drag left 1 2 3 4 shift 5", "numbers go before shift/ctrl"},
        {"scroll 1 2 0", "CLICKS must be non-zero"},
        {"key Hyper", "key: unknown key 'Hyper'"},
        {"key", "key: unknown key ''"},
        {"hold W -1", "SECONDS must be in 0..600"},
        {"wait 1e6", "SECONDS must be in 0..600"},
        {"fly-to", "fly-to: expected a coordinate"},
        {"screenshot   ", "screenshot: expected a file"},
        {"set hud", "set: expected NAME VALUE"},
        {"click 1 2\0", "NUL byte"},
    };
    for (const auto& [text, want] : cases) {
        INFO(text);
        const std::string script = std::string("wait 0\n") + text;
        const auto r = parseViewerScript(
            std::string(text) == "click 1 2" ? std::string("wait 0\nclick 1 2\0", 17) : script,
            "s");
        REQUIRE(!r);
        CHECK(r.error().rfind("s:2: ", 0) == 0);
        CHECK(r.error().find(want) != std::string::npos);
    }
}

TEST_CASE("ViewerScript: key names are GLFW's keys", "[viewer][script]") {
    CHECK(glfwKeyFromName("a") == GLFW_KEY_A);
    CHECK(glfwKeyFromName("Z") == GLFW_KEY_Z);
    CHECK(glfwKeyFromName("7") == GLFW_KEY_7);
    CHECK(glfwKeyFromName("?") == GLFW_KEY_SLASH);
    CHECK(glfwKeyFromName("PageDown") == GLFW_KEY_PAGE_DOWN);
    CHECK(glfwKeyFromName("F1") == GLFW_KEY_F1);
    CHECK(glfwKeyFromName("f12") == GLFW_KEY_F12);
    CHECK(glfwKeyFromName("F13") == -1);
    CHECK(glfwKeyFromName("F") == GLFW_KEY_F);
    CHECK(glfwKeyFromName("") == -1);
    CHECK(glfwKeyFromName("ctrl") == -1);
}
