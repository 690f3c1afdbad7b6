// terracast loads OpenImageIO (libterracast_oiio.so, io/src/ImageBackend.h) only
// when an image is read or written: what the dynamic loader maps, per command.

#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "app/HostileSupport.h"
#include "io/IoTestSupport.h"

using namespace terracast::test;
namespace fs = std::filesystem;

TEST_CASE("image module: info loads no OpenImageIO, render loads it on first image", "[cli]") {
    TempDir dir;
    // LD_DEBUG=files: the dynamic loader names every object it maps, NEEDED or dlopen'ed.
    const auto info = runTerracast(
        "info " + quote(samplePath()) + " --cache-dir " + quote(dir.file("c")), "LD_DEBUG=files");
    INFO(info.output);
    REQUIRE(info.exitCode == 0);
    REQUIRE(info.output.find("file=libgdal") != std::string::npos);  // the listing is there
    REQUIRE(info.output.find("libOpenImageIO") == std::string::npos);
    REQUIRE(info.output.find("libterracast_oiio") == std::string::npos);

    const auto png = dir.file("view.png");
    const auto render =
        runTerracast("render " + quote(samplePath()) + " --size 64x36 --cache-dir " +
                         quote(dir.file("c")) + " -o " + quote(png),
                     "LD_DEBUG=files");
    INFO(render.output);
    REQUIRE(render.exitCode == 0);
    REQUIRE(render.output.find("libterracast_oiio.so") != std::string::npos);
    REQUIRE(render.output.find("file=libOpenImageIO") != std::string::npos);
    REQUIRE(fs::file_size(png) > 0);
}

TEST_CASE("image module: without it image commands fail in one line, others still run", "[cli]") {
    // A copy of the binary in DIR/bin: its RUNPATH ($ORIGIN/../lib) names DIR/lib,
    // where there is no module.
    TempDir dir;
    fs::create_directories(dir.path() / "bin");
    const fs::path copy = dir.path() / "bin" / "terracast";
    fs::copy_file(terracastBinary(), copy);
    const std::string script = dir.file("run.sh");
    auto run = [&](const std::string& args) {
        std::ofstream(script) << quote(copy.string()) << " " << args << "\n";
        return runScript(script);
    };
    const auto info = run("info " + quote(samplePath()) + " --cache-dir " + quote(dir.file("c")));
    INFO(info.output);
    REQUIRE(info.exitCode == 0);
    REQUIRE(info.output.find("512 x 512") != std::string::npos);

    const auto png = dir.file("view.png");
    const auto render = run("render " + quote(samplePath()) + " --size 64x36 --cache-dir " +
                            quote(dir.file("c")) + " -o " + quote(png));
    INFO(render.output);
    REQUIRE(render.exitCode == 1);
    REQUIRE(countOf(render.output, "terracast: error:") == 1);
    REQUIRE(
        render.output.find(png + ": cannot load terracast's image module libterracast_oiio.so") !=
        std::string::npos);
    REQUIRE_FALSE(fs::exists(png));
}
