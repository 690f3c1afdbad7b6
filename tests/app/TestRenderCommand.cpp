#include <filesystem>
#include <fstream>

#include <OpenImageIO/imageio.h>
#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

/// Lines of output that start with "terracast: error:".
int errorLines(const std::string& output) {
    int n = 0;
    for (std::size_t p = output.find("terracast: error:"); p != std::string::npos;
         p = output.find("terracast: error:", p + 1))
        ++n;
    return n;
}

/// The command fails with exit 1 and one error line mentioning `needle`, and
/// leaves nothing at `output`.
void requireCleanFailure(const CommandResult& r, const std::string& needle,
                         const fs::path& output) {
    INFO(r.output);
    REQUIRE(r.exitCode == 1);
    REQUIRE(errorLines(r.output) == 1);
    REQUIRE(r.output.find(needle) != std::string::npos);
    REQUIRE_FALSE(fs::exists(output));
    // No temporary leftovers beside the output either.
    if (fs::is_directory(output.parent_path()))
        for (const auto& e : fs::directory_iterator(output.parent_path()))
            REQUIRE(e.path().string().find(".tmp.") == std::string::npos);
}

}  // namespace

TEST_CASE("render: the sample renders to a PNG and a depth EXR", "[cli]") {
    TempDir dir;
    const auto png = dir.file("view.png"), exr = dir.file("depth.exr");
    const auto r = runTerracast("render " + quote(samplePath()) + " --size 160x90 --no-cache -o " +
                                quote(png) + " --depth " + quote(exr));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    auto in = OIIO::ImageInput::open(png);
    REQUIRE(in);
    REQUIRE(in->spec().width == 160);
    REQUIRE(in->spec().height == 90);
    REQUIRE(in->spec().get_string_attribute("terracast:camera").size() > 10);
    in->close();
    auto depth = OIIO::ImageInput::open(exr);
    REQUIRE(depth);
    std::vector<float> d(160 * 90);
    REQUIRE(depth->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, d.data()));
    int sky = 0, ground = 0;
    for (float v : d) (std::isinf(v) ? sky : ground)++;
    REQUIRE(ground > 160 * 90 / 4);  // the default camera frames the whole dataset
    REQUIRE(sky > 0);                // and the horizon
}

TEST_CASE("render: bad input gets one clear error line, exit 1 and no output", "[cli]") {
    TempDir dir;
    const fs::path out = dir.path() / "out.png";
    const std::string o = " --no-cache -o " + quote(out.string());

    SECTION("a file that is not a raster") {
        const auto txt = dir.file("notes.tif");
        std::ofstream(txt) << "this is not a GeoTIFF\n";
        requireCleanFailure(runTerracast("render " + quote(txt) + o), "notes.tif", out);
    }
    SECTION("a truncated GeoTIFF") {
        const auto cut = dir.file("cut.tif");
        fs::copy_file(samplePath(), cut);
        fs::resize_file(cut, fs::file_size(cut) / 2);
        requireCleanFailure(runTerracast("render " + quote(cut) + o), "cut.tif", out);
    }
    SECTION("an all-nodata DEM") {
        const auto empty = dir.file("empty.tif");
        const double gt[6] = {500000, 30, 0, 5000000, 0, -30};
        const double nodata = -9999;
        writeGeoTiff(empty, 16, 16, std::vector<float>(256, -9999.0f), 32633, gt, &nodata);
        requireCleanFailure(runTerracast("render " + quote(empty) + o), "empty.tif", out);
    }
    SECTION("a camera below the terrain") {
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --camera 45.9,7.0,100,0,-10" + o),
            "below the terrain", out);
    }
    SECTION("absurd camera values") {
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --camera 45.9,7.0,1e12,0,-10" + o),
            "sensible range", out);
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --camera 45.9,7.0,3000,0,500" + o),
            "pitch", out);
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --camera 45.9,nan,3000,0,-5" + o),
            "--camera", out);
        requireCleanFailure(runTerracast("render " + quote(samplePath()) + " --fov 180" + o),
                            "--fov", out);
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --camera 10,7.0,3000,0,-30" + o),
            "sensible range", out);
    }
    SECTION("image sizes 0x0 and 100000x100000") {
        requireCleanFailure(runTerracast("render " + quote(samplePath()) + " --size 0x0" + o),
                            "--size", out);
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --size 100000x100000" + o), "--size",
            out);
    }
    SECTION("an unwritable output path") {
        const fs::path missing = dir.path() / "no" / "such" / "dir" / "out.png";
        requireCleanFailure(runTerracast("render " + quote(samplePath()) + " --no-cache -o " +
                                         quote(missing.string())),
                            "does not exist", missing);
        const fs::path notImage = dir.path() / "out.xyz";
        requireCleanFailure(runTerracast("render " + quote(samplePath()) + " --no-cache -o " +
                                         quote(notImage.string())),
                            "out.xyz", notImage);
    }
    SECTION("a bad colour ramp") {
        const auto ramp = dir.file("ramp.txt");
        std::ofstream(ramp) << "0 0 0 0\n100 oops\n";
        requireCleanFailure(
            runTerracast("render " + quote(samplePath()) + " --color-ramp " + quote(ramp) + o),
            "line 2", out);
    }
}

TEST_CASE("render: a DEM without CRS renders in pixel units with a warning", "[cli]") {
    TempDir dir;
    const auto plain = dir.file("plain.tif");
    std::vector<float> h(64 * 48);
    for (int j = 0; j < 48; ++j)
        for (int i = 0; i < 64; ++i)
            h[std::size_t(j * 64 + i)] = float(5.0 * std::sin(i * 0.2) + 0.1 * j);
    writeGeoTiff(plain, 64, 48, h, 0, nullptr);
    const auto out = dir.file("plain.png");
    const auto r =
        runTerracast("render " + quote(plain) + " --no-cache --size 64x36 -o " + quote(out));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(r.output.find("warning") != std::string::npos);
    REQUIRE(r.output.find("CRS") != std::string::npos);
    REQUIRE(fs::exists(out));
}

TEST_CASE("info: text and JSON describe the sample", "[cli]") {
    TempDir dir;
    const auto text =
        runTerracast("info " + quote(samplePath()) + " --cache-dir " + quote(dir.file("c")));
    INFO(text.output);
    REQUIRE(text.exitCode == 0);
    REQUIRE(text.output.find("512 x 512") != std::string::npos);
    REQUIRE(text.output.find("EPSG:32632") != std::string::npos);
    const auto json =
        runTerracast("info --json " + quote(samplePath()) + " --cache-dir " + quote(dir.file("c")));
    REQUIRE(json.exitCode == 0);
    REQUIRE(json.output.find("\"epsg\": 32632") != std::string::npos);
    REQUIRE(json.output.find("\"cache_hit\": true") != std::string::npos);  // second open maps it
}
