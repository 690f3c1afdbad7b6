#include <cmath>
#include <cstdlib>

#include <OpenImageIO/imageio.h>
#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;

namespace {

std::vector<unsigned char> readRgb(const std::string& path, int& w, int& h) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    w = in->spec().width;
    h = in->spec().height;
    std::vector<unsigned char> px(std::size_t(w) * std::size_t(h) * 3);
    REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    return px;
}

/// Renders the sample with `earthArgs` and compares it with `golden` (in tests/golden/).
void checkGolden(const std::string& earthArgs, const std::string& golden) {
    TempDir dir;
    const auto out = dir.file("sample.png");
    const auto r = runTerracast("render " + quote(samplePath()) +
                                " --no-cache --size 320x180 --shadows --exaggeration 1.5 " +
                                earthArgs + " -o " + quote(out));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    int w = 0, h = 0, gw = 0, gh = 0;
    const auto img = readRgb(out, w, h);
    const auto ref = readRgb(sourceDir() + "/tests/golden/" + golden, gw, gh);
    REQUIRE(w == gw);
    REQUIRE(h == gh);
    double sumAbs = 0;
    std::size_t bad = 0;
    for (std::size_t k = 0; k < img.size(); ++k) {
        const int d = std::abs(int(img[k]) - int(ref[k]));
        sumAbs += d;
        if (d > 12) ++bad;
    }
    const double meanAbs = sumAbs / double(img.size());
    INFO("mean abs difference " << meanAbs << ", channels off by > 12: " << bad);
    // Threshold: rounding of shading may move a few levels; geometry changes move many.
    REQUIRE(meanAbs < 0.5);
    REQUIRE(double(bad) < 0.002 * double(img.size()));
}

}  // namespace

// The goldens are refreshed by scripts/refresh-golden (the same command lines).
TEST_CASE("Golden image: the sample render matches tests/golden/sample_320x180.png (flat Earth)",
          "[golden]") {
    checkGolden("--earth flat", "sample_320x180.png");
}

TEST_CASE("Golden image: the sample render matches tests/golden/sample_round_320x180.png",
          "[golden]") {
    checkGolden("", "sample_round_320x180.png");
}

// The facets as they were lit before smooth normals became the default: this golden is
// the flat-Earth render of the version before them, kept unchanged.
TEST_CASE("Golden image: --flat-shading matches tests/golden/sample_flat_shading_320x180.png",
          "[golden]") {
    checkGolden("--earth flat --flat-shading", "sample_flat_shading_320x180.png");
}
