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

}  // namespace

// The golden is refreshed by scripts/refresh-golden (the same command line).
TEST_CASE("Golden image: the sample render matches tests/golden/sample_320x180.png", "[golden]") {
    TempDir dir;
    const auto out = dir.file("sample.png");
    const auto r =
        runTerracast("render " + quote(samplePath()) +
                     " --no-cache --size 320x180 --shadows --exaggeration 1.5 -o " + quote(out));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    int w = 0, h = 0, gw = 0, gh = 0;
    const auto img = readRgb(out, w, h);
    const auto golden = readRgb(sourceDir() + "/tests/golden/sample_320x180.png", gw, gh);
    REQUIRE(w == gw);
    REQUIRE(h == gh);
    double sumAbs = 0;
    std::size_t bad = 0;
    for (std::size_t k = 0; k < img.size(); ++k) {
        const int d = std::abs(int(img[k]) - int(golden[k]));
        sumAbs += d;
        if (d > 12) ++bad;
    }
    const double meanAbs = sumAbs / double(img.size());
    INFO("mean abs difference " << meanAbs << ", channels off by > 12: " << bad);
    // Threshold: rounding of shading may move a few levels; geometry changes move many.
    REQUIRE(meanAbs < 0.5);
    REQUIRE(double(bad) < 0.002 * double(img.size()));
}
