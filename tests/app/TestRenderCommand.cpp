#include <cstring>
#include <filesystem>
#include <fstream>

#include <OpenImageIO/imageio.h>
#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "app/ImageSupport.h"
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

namespace {

std::vector<float> readFloats(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    std::vector<float> v(std::size_t(in->spec().width) * std::size_t(in->spec().height) *
                         std::size_t(in->spec().nchannels));
    REQUIRE(in->read_image(0, 0, 0, in->spec().nchannels, OIIO::TypeDesc::FLOAT, v.data()));
    return v;
}

}  // namespace

TEST_CASE("render: a camera path renders every frame as the same cameras one by one", "[cli]") {
    TempDir dir;
    const auto path = dir.file("path.json");
    std::ofstream(path) << R"([
      {"lat": 45.80, "lon": 6.90, "height": 4500, "heading": 20, "pitch": -25, "fov": 50},
      {"look_at": {"lat": 45.90, "lon": 7.00}, "range": 12000, "heading": 200, "pitch": -40},
      {"look_at": {"lat": 45.85, "lon": 6.95, "height": 1500}, "range": 20000, "heading": 90, "pitch": -20}
    ])";
    const std::string common = quote(samplePath()) + " --no-cache --size 96x64 ";
    const auto r = runTerracast("render " + common + "--path " + quote(path) + " --stats -o " +
                                quote(dir.file("frame_%02d.png")));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(r.output.find("frame 2:") != std::string::npos);  // per-frame stats
    // Progress: each frame counted out of all, with the time left.
    REQUIRE(r.output.find("terracast: frame 1/3 ") != std::string::npos);
    REQUIRE(r.output.find("terracast: frame 2/3 ") != std::string::npos);
    REQUIRE(r.output.find("ETA") != std::string::npos);
    REQUIRE(r.output.find("terracast: frame 3/3 ") != std::string::npos);
    REQUIRE(r.output.find("ETA done") != std::string::npos);
    const std::string singles[] = {
        "--camera 45.80,6.90,4500,20,-25 --fov 50",
        "--look-at 45.90,7.00 --range 12000 --heading 200 --pitch -40",
        "--look-at 45.85,6.95,1500 --range 20000 --heading 90 --pitch -20",
    };
    for (int k = 0; k < 3; ++k) {
        const std::string index = std::to_string(k);
        const auto one = dir.file(std::string("one_").append(index).append(".png"));
        const auto s = runTerracast("render " + common + singles[k] + " -o " + quote(one));
        INFO(s.output);
        REQUIRE(s.exitCode == 0);
        const auto framed =
            readFloats(dir.file(std::string("frame_0").append(index).append(".png")));
        REQUIRE(framed == readFloats(one));
    }
}

TEST_CASE("render: bad camera path files are clear errors", "[cli]") {
    TempDir dir;
    const fs::path out = dir.path() / "f_%03d.png";
    const auto path = dir.file("bad.json");
    const std::string cmd = "render " + quote(samplePath()) + " --no-cache --path " + quote(path) +
                            " -o " + quote(out.string());
    SECTION("not JSON") {
        std::ofstream(path) << "[{\"lat\": 45.8,";
        requireCleanFailure(runTerracast(cmd), "bad.json: not valid JSON",
                            dir.path() / "f_000.png");
    }
    SECTION("a missing field") {
        std::ofstream(path) << R"([{"lat": 45.8, "lon": 6.9}])";
        requireCleanFailure(runTerracast(cmd), "camera 0: missing \"height\"",
                            dir.path() / "f_000.png");
    }
    SECTION("a camera under the terrain") {
        std::ofstream(path)
            << R"([{"lat": 45.8, "lon": 6.9, "height": 5000}, {"lat": 45.8, "lon": 6.9, "height": 10}])";
        requireCleanFailure(runTerracast(cmd), "camera 1: camera at", dir.path() / "f_000.png");
    }
}

TEST_CASE("render: without OpenGL one warning, the CPU pyramid walk and the same image", "[cli]") {
    TempDir dir;
    const std::string common = "render " + quote(samplePath()) + " --no-cache --size 120x80 ";
    const auto gl = runTerracast(common + "-o " + quote(dir.file("gl.png")) + " --depth " +
                                 quote(dir.file("gl.exr")));
    const auto nogl = runTerracast(
        common + "-o " + quote(dir.file("nogl.png")) + " --depth " + quote(dir.file("nogl.exr")),
        "TERRACAST_NO_GL=1");
    INFO(gl.output << nogl.output);
    REQUIRE(gl.exitCode == 0);
    REQUIRE(nogl.exitCode == 0);
    REQUIRE(gl.output.find("warning") == std::string::npos);
    std::size_t warnings = 0;
    for (auto p = nogl.output.find("warning"); p != std::string::npos;
         p = nogl.output.find("warning", p + 1))
        ++warnings;
    REQUIRE(warnings == 1);
    REQUIRE(readFloats(dir.file("gl.png")) == readFloats(dir.file("nogl.png")));
    REQUIRE(readFloats(dir.file("gl.exr")) == readFloats(dir.file("nogl.exr")));
}

TEST_CASE("an option typo exits 1 and suggests the option meant, and --help exits 0", "[cli]") {
    TempDir dir;
    const auto typo = runTerracast("render " + quote(samplePath()) + " --fvo 30 -o " +
                                   quote(dir.file("x.png")));
    CHECK(typo.exitCode == 1);
    CHECK(typo.output.find("did you mean --fov?") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir.file("x.png")));
    const auto far = runTerracast("viewshed " + quote(samplePath()) + " --completely-wrong 1");
    CHECK(far.exitCode == 1);
    CHECK(far.output.find("did you mean") == std::string::npos);
    CHECK(runTerracast("render --help").exitCode == 0);
}

namespace {

/// The two files hold the same numbers bit for bit (NaN for sky in a georef raster).
bool sameBits(const std::string& a, const std::string& b) {
    const std::vector<float> va = readFloats(a), vb = readFloats(b);
    return va.size() == vb.size() &&
           std::memcmp(va.data(), vb.data(), va.size() * sizeof(float)) == 0;
}

}  // namespace

TEST_CASE(
    "render: --samples and --flat-shading change the colours, not the hits that --depth "
    "and --georef report",
    "[cli][shading]") {
    TempDir dir;
    const std::string common =
        "render " + quote(samplePath()) + " --no-cache --size 160x90 --shadows --georef ";
    auto render = [&](const std::string& name, const std::string& args) {
        const auto r = runTerracast(common + args + " -o " + quote(dir.file(name + ".png")) +
                                    " --depth " + quote(dir.file(name + ".exr")));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
    };
    render("smooth", "");
    render("flat", "--flat-shading");
    render("samples", "--samples 4");
    render("flat_earth", "--earth flat --samples 9");
    render("flat_earth_one", "--earth flat");
    for (const char* name : {"flat", "samples"}) {
        INFO(name);
        REQUIRE(sameBits(dir.file(std::string(name) + ".exr"), dir.file("smooth.exr")));
        REQUIRE(
            sameBits(dir.file(std::string(name) + ".georef.tif"), dir.file("smooth.georef.tif")));
        REQUIRE(readFloats(dir.file(std::string(name) + ".png")) !=
                readFloats(dir.file("smooth.png")));
    }
    REQUIRE(sameBits(dir.file("flat_earth.exr"), dir.file("flat_earth_one.exr")));
    REQUIRE(sameBits(dir.file("flat_earth.georef.tif"), dir.file("flat_earth_one.georef.tif")));
    // Not a square number of rays: one error, no image.
    const auto bad = runTerracast(common + "--samples 3 -o " + quote(dir.file("bad.png")));
    requireCleanFailure(bad, "--samples 3", dir.path() / "bad.png");
}

TEST_CASE(
    "render: a far view of Mt Hood is not striped with the smooth normals, and its hits "
    "are --flat-shading's",
    "[cli][shading][realdata]") {
    const std::string dem = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
    if (dem.empty()) return;
    TempDir dir;
    const std::string common = "render " + quote(dem) + " --cache-dir " + quote(dir.file("cache")) +
                               " --look-at 45.3736,-121.6960 --range 40000 --heading 0 --pitch -5 "
                               "--fov 25 --size 480x270 --haze 0 --color-ramp " +
                               quote(dir.file("white.txt")) + " ";
    std::ofstream(dir.file("white.txt")) << "0 255 255 255\n";
    auto render = [&](const std::string& name, const std::string& args) {
        const auto r = runTerracast(common + args + " -o " + quote(dir.file(name + ".png")) +
                                    " --depth " + quote(dir.file(name + ".exr")));
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        return readImage8(dir.file(name + ".png"));
    };
    const Image8 smooth = render("smooth", ""), flat = render("flat", "--flat-shading");
    const std::vector<float> depth = readFloats(dir.file("smooth.exr"));
    REQUIRE(depth == readFloats(dir.file("flat.exr")));
    // Stripe energy: the mean difference between horizontal neighbours on the terrain.
    auto stripes = [&](const Image8& img) {
        double sum = 0;
        int n = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x + 1 < img.width; ++x) {
                const std::size_t p = std::size_t(y * img.width + x);
                if (!std::isfinite(depth[p]) || !std::isfinite(depth[p + 1])) continue;
                sum += std::abs(int(img.at(x, y)[0]) - int(img.at(x + 1, y)[0]));
                ++n;
            }
        REQUIRE(n > img.width * img.height / 10);
        return sum / n;
    };
    const double flatStripes = stripes(flat), smoothStripes = stripes(smooth);
    WARN("Mt Hood from 40 km, pitch -5: mean horizontal neighbour difference "
         << flatStripes << " levels flat, " << smoothStripes << " smooth");
    REQUIRE(smoothStripes < 0.5 * flatStripes);
}
