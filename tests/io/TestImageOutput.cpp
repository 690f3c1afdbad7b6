// ImageOutput: images written through OpenImageIO read back as they were, with
// their metadata, and a path that cannot be written is refused before any work.
#include <OpenImageIO/imageio.h>

#include <catch2/catch.hpp>

#include <terracast/io/ImageOutput.h>

#include "IoTestSupport.h"

using namespace terracast;
using terracast::test::TempDir;

namespace {

RgbImage gradient(int w, int h) {
    RgbImage image;
    image.width = w;
    image.height = h;
    image.rgb.resize(std::size_t(w) * std::size_t(h) * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            auto* p = &image.rgb[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 3];
            p[0] = std::uint8_t(x * 255 / std::max(1, w - 1));
            p[1] = std::uint8_t(y * 255 / std::max(1, h - 1));
            p[2] = std::uint8_t((x * 7 + y * 13) & 255);
        }
    return image;
}

}  // namespace

TEST_CASE("ImageOutput: PNG and TIFF round-trip bit-exactly with their metadata", "[io][image]") {
    TempDir dir;
    const RgbImage image = gradient(37, 21);
    for (const char* name : {"a.png", "a.tif"}) {
        const std::string path = dir.file(name);
        REQUIRE(io::writeRgbImage(
            path, image,
            {{"ImageDescription", "a gradient"}, {"terracast:camera", "45,7,3000,0,-30"}}));
        auto in = OIIO::ImageInput::open(path);
        REQUIRE(in);
        const OIIO::ImageSpec& spec = in->spec();
        CHECK(spec.width == 37);
        CHECK(spec.height == 21);
        CHECK(spec.nchannels == 3);
        CHECK(spec.get_string_attribute("ImageDescription") == "a gradient");
        // Attributes of our own survive in PNG's text chunks (TIFF has no place).
        if (std::string(name) == "a.png")
            CHECK(spec.get_string_attribute("terracast:camera") == "45,7,3000,0,-30");
        std::vector<std::uint8_t> back(image.rgb.size());
        REQUIRE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, back.data()));
        CHECK(back == image.rgb);
    }
}

TEST_CASE("ImageOutput: a float image keeps its values and channel name", "[io][image]") {
    TempDir dir;
    const std::vector<float> values = {0.5f,  1e6f,  std::numeric_limits<float>::infinity(),
                                       3.25f, -2.0f, 0.0f};
    const std::string path = dir.file("d.exr");
    REQUIRE(io::writeFloatImage(path, 3, 2, values, "distance"));
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    CHECK(in->spec().nchannels == 1);
    CHECK(in->spec().channel_name(0) == "distance");
    std::vector<float> back(values.size());
    REQUIRE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, back.data()));
    CHECK(back == values);
}

TEST_CASE("ImageOutput: a path that cannot take an image is refused up front", "[io][image]") {
    TempDir dir;
    CHECK(io::checkImagePath(dir.file("ok.png")));
    CHECK_FALSE(io::checkImagePath(dir.file("unknown.format-xyz")));
    CHECK_FALSE(io::checkImagePath(dir.file("missing-dir/a.png")));
    CHECK_FALSE(io::checkImagePath(dir.path()));  // a directory
    const auto r = io::writeRgbImage(dir.file("missing-dir/a.png"), gradient(4, 4));
    REQUIRE_FALSE(r);
    CHECK_THAT(r.error(), Catch::Contains("a.png"));
    CHECK_FALSE(std::filesystem::exists(dir.file("missing-dir")));
}
