// InputPaths and virtual sources: what directories, globs and file lists name, and
// DEM sources on GDAL's virtual file systems (/vsizip/ here; /vsicurl/ in
// tests/app/TestDatasetInputs.cpp, against a local web server).

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <sys/stat.h>

#include <catch2/catch.hpp>

#include <TestData.h>
#include <TestFiles.h>
#include <io/IoTestSupport.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/InputFile.h>
#include <terracast/io/InputPaths.h>
#include <terracast/io/Mosaic.h>
#include <terracast/io/SourceFingerprint.h>

using namespace terracast;
using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

void touch(const fs::path& path) { std::ofstream(path) << "x"; }

std::vector<std::string> expanded(const std::vector<std::string>& inputs,
                                  const std::string& list = {}) {
    auto files = io::expandInputs(inputs, list);
    INFO((files ? std::string() : files.error()));
    REQUIRE(files);
    return files.value();
}

std::string expansionError(const std::vector<std::string>& inputs, const std::string& list = {}) {
    auto files = io::expandInputs(inputs, list);
    REQUIRE_FALSE(files);
    CHECK(files.error().find('\n') == std::string::npos);
    return files.error();
}

}  // namespace

TEST_CASE("InputPaths: a directory, a glob and a file list name what listing the files does",
          "[io][inputs]") {
    TempDir dir;
    const fs::path tiles = dir.path() / "tiles";
    fs::create_directories(tiles / "sub.tif");  // a directory with a raster's name: not a tile
    for (const char* name : {"N45E007.hgt", "N44E006.hgt", "N45E006.HGT", "S35E145.tif",
                             "N00E011.hgt.zip", "notes.txt", "S35E145.tif.aux.xml"})
        touch(tiles / name);
    const std::string t = tiles.string() + "/";
    // Sorted by name (byte order: upper case first), non-rasters and directories left out.
    const std::vector<std::string> rasters = {t + "N00E011.hgt.zip", t + "N44E006.hgt",
                                              t + "N45E006.HGT", t + "N45E007.hgt",
                                              t + "S35E145.tif"};
    SECTION("a directory") { CHECK(expanded({tiles.string()}) == rasters); }
    SECTION("a glob, sorted, beside a plain file and a virtual path") {
        CHECK(expanded({t + "S35E145.tif", t + "N4?E00[67].hgt", "/vsizip/a.zip/b.hgt"}) ==
              std::vector<std::string>{t + "S35E145.tif", t + "N44E006.hgt", t + "N45E007.hgt",
                                       "/vsizip/a.zip/b.hgt"});
    }
    SECTION("a file whose name looks like a pattern is itself") {
        touch(tiles / "odd[1].tif");
        CHECK(expanded({t + "odd[1].tif"}) == std::vector<std::string>{t + "odd[1].tif"});
    }
    SECTION("a file list: comments, blank lines, CRLF, spaces, relative and absolute paths") {
        const fs::path list = dir.path() / "lists" / "tiles.txt";
        fs::create_directories(list.parent_path());
        std::ofstream(list) << "# the Alps\r\n"
                            << "\n"
                            << "  ../tiles/N44E006.hgt  \r\n"
                            << "   # indented comment\n"
                            << t + "N45E007.hgt\n"
                            << "../tiles/S35E1*.tif\n"
                            << "../tiles";  // a directory, no newline at the end
        std::vector<std::string> expected = {
            (list.parent_path() / "../tiles/N44E006.hgt").string(), t + "N45E007.hgt",
            (list.parent_path() / "../tiles/S35E145.tif").string()};
        for (const auto& f : rasters)
            expected.push_back((list.parent_path() / "../tiles" / fs::path(f).filename()).string());
        CHECK(expanded({}, list.string()) == expected);
        // After the files given on the command line.
        expected.insert(expected.begin(), t + "S35E145.tif");
        CHECK(expanded({t + "S35E145.tif"}, list.string()) == expected);
    }
}

TEST_CASE("InputPaths: an empty directory, an unmatched glob and bad lists are errors naming them",
          "[io][inputs]") {
    TempDir dir;
    fs::create_directories(dir.path() / "empty");
    touch(dir.path() / "empty" / "readme.txt");
    const std::string empty = dir.file("empty");
    CHECK_THAT(expansionError({empty}),
               Catch::StartsWith(empty + ": is a directory that holds no raster files (.tif"));
    const std::string pattern = dir.file("tiles/*.hgt");
    CHECK(expansionError({pattern}) == pattern + ": no file matches it");

    const std::string missing = dir.file("none.txt");
    CHECK(expansionError({}, missing) == missing + ": no such file");
    const std::string comments = dir.file("comments.txt");
    std::ofstream(comments) << "# nothing here\n\n   \n";
    CHECK(expansionError({}, comments) ==
          comments + ": names no files (only blank lines and # comments)");
    const std::string binary = dir.file("N45E006.hgt");
    std::ofstream(binary, std::ios::binary) << std::string("\x01\x02\0\x03", 4);
    CHECK(expansionError({}, binary) == binary + ": holds NUL bytes, not a list of paths");
    const std::string badLine = dir.file("bad.txt");
    std::ofstream(badLine) << "# tiles\n" << empty << "\n";
    CHECK_THAT(expansionError({}, badLine),
               Catch::StartsWith(badLine + ":2: " + empty + ": is a directory that holds no"));
    const std::string fifo = dir.file("list.fifo");
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    CHECK_THAT(expansionError({}, fifo), Catch::Contains("not a regular file"));
    // Nothing given at all is no error here: the dataset says "no DEM files given".
    CHECK(expanded({}).empty());
}

TEST_CASE("InputPaths: inputs terracast reads itself refuse GDAL virtual paths by name",
          "[io][inputs]") {
    CHECK(io::isGdalVirtualPath("/vsizip/a.zip/b.hgt"));
    CHECK(io::isGdalVirtualPath("/vsicurl/https://example.org/a.tif"));
    CHECK_FALSE(io::isGdalVirtualPath("/data/vsi/a.tif"));
    auto ramp = io::checkRegularInput("/vsizip/ramps.zip/ramp.txt", "a colour ramp");
    REQUIRE_FALSE(ramp);
    CHECK(
        ramp.error() ==
        "/vsizip/ramps.zip/ramp.txt: a colour ramp must be a local file, not a GDAL virtual path");
}

TEST_CASE("InputPaths: a /vsizip/ member is a source, fingerprinted by its archive",
          "[io][inputs][realdata]") {
    TempDir dir;
    const auto tile = copyZippedTile(dir);
    if (!tile) return;
    const fs::path& zip = tile->zip;
    const std::string& member = tile->member;

    SECTION("it exists; its archive's stat line makes a rewrite stale") {
        auto fp = io::fingerprintSources({member});
        INFO((fp ? std::string() : fp.error()));
        REQUIRE(fp);
        REQUIRE(fp->canonicalPaths.size() == 1);
        CHECK(fp->canonicalPaths[0] == "/vsizip/" + fs::canonical(zip).string() + "/N00E011.hgt");
        CHECK(fp->text.find(fs::canonical(zip).string() + "\t" +
                            std::to_string(fs::file_size(zip)) + "\t") != std::string::npos);
        CHECK(fp->text.find(fp->canonicalPaths[0] + "\t2884802\t") != std::string::npos);
        // The same bytes written again: the archive's change time moves.
        const std::string bytes = fileText(zip.string());
        std::ofstream(zip, std::ios::binary | std::ios::trunc) << bytes;
        auto again = io::fingerprintSources({member});
        REQUIRE(again);
        CHECK(again->text != fp->text);
    }
    SECTION("it opens as the .hgt.zip itself does") {
        io::OpenOptions options;
        options.useCache = false;
        options.showProgress = false;
        auto viaMember = io::Dataset::open({member}, options);
        INFO((viaMember ? std::string() : viaMember.error()));
        REQUIRE(viaMember);
        auto viaZip = io::Dataset::open({zip.string()}, options);
        REQUIRE(viaZip);
        CHECK(viaMember->info().width == 1201);
        CHECK(viaMember->info().geoTransform == viaZip->info().geoTransform);
        // gdallocationinfo -valonly N00E011.hgt.zip 600 600 = 413
        CHECK(viaMember->heights().at(600, 600) == 413);
    }
    SECTION("a member that is not there is an error naming it") {
        const std::string absent = "/vsizip/" + zip.string() + "/N00E012.hgt";
        auto fp = io::fingerprintSources({absent});
        REQUIRE_FALSE(fp);
        CHECK(fp.error() == absent + ": no such file");
    }
    SECTION("the archive itself opens as its raster member, as the .zip does") {
        CHECK(io::gdalPathFor("/vsizip/" + zip.string()) == member);
        CHECK(io::fingerprintSources({"/vsizip/" + zip.string()}));
    }
    SECTION("an archive that is a FIFO is refused before GDAL reads it") {
        const std::string fifo = dir.file("pipe.zip");
        REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
        auto fp = io::fingerprintSources({"/vsizip/" + fifo + "/N00E011.hgt"});
        REQUIRE_FALSE(fp);
        CHECK_THAT(fp.error(), Catch::Contains("is not a regular file"));
    }
    SECTION("a VRT member in an archive counts, found relative to the VRT") {
        const fs::path vrt = dir.path() / "tile.vrt";
        std::ofstream(vrt) << "<VRTDataset rasterXSize=\"1201\" rasterYSize=\"1201\">"
                              "<VRTRasterBand dataType=\"Int16\" band=\"1\"><SimpleSource>"
                              "<SourceFilename relativeToVRT=\"1\">/vsizip/tiles.zip/N00E011.hgt"
                              "</SourceFilename><SourceBand>1</SourceBand></SimpleSource>"
                              "</VRTRasterBand></VRTDataset>\n";
        auto fp = io::fingerprintSources({vrt.string()});
        INFO((fp ? std::string() : fp.error()));
        REQUIRE(fp);
        CHECK(fp->text.find("/vsizip/" + fs::canonical(zip).string() + "/N00E011.hgt\t2884802") !=
              std::string::npos);
    }
}
