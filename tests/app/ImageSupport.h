#pragma once
// Reading back what terracast wrote: 8-bit images, depth EXRs, the camera metadata.

#include <cstdio>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>
#include <catch2/catch.hpp>

#include <terracast/core/Camera.h>

namespace terracast::test {

struct Image8 {
    int width = 0, height = 0, channels = 0;
    std::vector<unsigned char> pixels;
    std::string camera;  ///< terracast:camera: the camera file's JSON
    double fovDeg = 0;
    const unsigned char* at(int x, int y) const {
        return pixels.data() +
               std::size_t(channels) * (std::size_t(y) * std::size_t(width) + std::size_t(x));
    }
};

inline Image8 readImage8(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    Image8 img;
    img.width = in->spec().width;
    img.height = in->spec().height;
    img.channels = in->spec().nchannels;
    img.camera = in->spec().get_string_attribute("terracast:camera");
    img.fovDeg = std::stod(in->spec().get_string_attribute("terracast:fov", "0"));
    img.pixels.resize(std::size_t(img.width * img.height * img.channels));
    REQUIRE(in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::UINT8, img.pixels.data()));
    in->close();
    return img;
}

inline std::vector<float> readDepth(const std::string& path, int width, int height) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    REQUIRE(in->spec().width == width);
    REQUIRE(in->spec().height == height);
    std::vector<float> d(std::size_t(width * height));
    REQUIRE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, d.data()));
    in->close();
    return d;
}

/// The pose in an image's terracast:camera metadata (the camera file's JSON form).
inline GeodeticPose parsePose(const std::string& text) {
    const auto j = nlohmann::json::parse(text, nullptr, false);
    REQUIRE(j.is_object());
    GeodeticPose p;
    p.latDeg = j.at("lat").get<double>();
    p.lonDeg = j.at("lon").get<double>();
    p.heightMeters = j.at("height").get<double>();
    p.headingDeg = j.at("heading").get<double>();
    p.pitchDeg = j.at("pitch").get<double>();
    p.rollDeg = j.value("roll", 0.0);
    return p;
}

}  // namespace terracast::test
