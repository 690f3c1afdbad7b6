// Cache files: bit-exact round trips, hits, and stale or damaged caches being rebuilt.

#include <cstring>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>

#include <TestData.h>
#include <io/IoTestSupport.h>
#include <terracast/io/CacheFile.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/SourceFingerprint.h>

using terracast::HeightField;
using terracast::io::CacheFile;
using terracast::io::CacheMetadata;
using terracast::io::CacheWriter;
using terracast::io::Dataset;
using terracast::io::OpenOptions;
using namespace terracast::test;
namespace fs = std::filesystem;

namespace {

OpenOptions cachedIn(const TempDir& dir, Warnings& warnings) {
    OpenOptions o;
    o.cacheDir = dir.path() / "cache";
    o.showProgress = false;
    o.warn = warnings.sink();
    return o;
}

/// Samples (tiled, padding included) and pyramid nodes are identical bit for bit.
void requireSameData(const Dataset& a, const Dataset& b) {
    REQUIRE(a.heights().width() == b.heights().width());
    REQUIRE(a.heights().height() == b.heights().height());
    const std::size_t samples =
        HeightField::tiledSampleCount(a.heights().width(), a.heights().height());
    CHECK(std::memcmp(a.heights().data(), b.heights().data(), samples * sizeof(float)) == 0);
    REQUIRE(a.pyramid().layout().nodeCount == b.pyramid().layout().nodeCount);
    REQUIRE(a.pyramid().levelCount() == b.pyramid().levelCount());
    CHECK(std::memcmp(a.pyramid().data(), b.pyramid().data(),
                      a.pyramid().layout().nodeCount * sizeof(terracast::MinMax)) == 0);
    CHECK(a.info().nodataFraction == b.info().nodataFraction);
    CHECK(a.info().minHeight == b.info().minHeight);
    CHECK(a.info().maxHeight == b.info().maxHeight);
    CHECK(a.info().geoTransform == b.info().geoTransform);
    CHECK(a.info().crsWkt == b.info().crsWkt);
    CHECK(a.info().epsg == b.info().epsg);
}

bool hasTempFiles(const fs::path& dir) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
    return false;
}

/// A private copy of a shared data file (so its mtime can change).
std::string copyOf(const std::string& source, const TempDir& dir) {
    const fs::path target = dir.path() / fs::path(source).filename();
    fs::copy_file(source, target);
    fs::permissions(target, fs::perms::owner_read | fs::perms::owner_write);
    return target.string();
}

}  // namespace

TEST_CASE("Cache: a cached open equals an in-memory open bit for bit, and the second open hits",
          "[realdata]") {
    const std::string source = dataFile("hgt/alps/N44E008.hgt");  // 25% voids
    if (source.empty()) return;
    TempDir dir;
    Warnings warnings;
    const OpenOptions options = cachedIn(dir, warnings);
    OpenOptions memory = options;
    memory.useCache = false;

    auto reference = Dataset::open({source}, memory);
    REQUIRE(reference.ok());
    auto first = Dataset::open({source}, options);
    REQUIRE(first.ok());
    CHECK_FALSE(first->info().cacheHit);
    REQUIRE_FALSE(first->info().cachePath.empty());
    CHECK(fs::path(first->info().cachePath).parent_path() == *options.cacheDir);
    CHECK(fs::path(first->info().cachePath).extension() == ".tcache");
    requireSameData(reference.value(), first.value());

    auto second = Dataset::open({source}, options);
    REQUIRE(second.ok());
    CHECK(second->info().cacheHit);
    CHECK(second->info().cachePath == first->info().cachePath);
    requireSameData(reference.value(), second.value());
    CHECK(second->info().nodata == -32768.0);
    CHECK(second->info().nodataFraction == Approx(359663.0 / (1201 * 1201)));  // README
    CHECK(warnings.lines.empty());
    CHECK_FALSE(hasTempFiles(*options.cacheDir));

    // The samples sit in the cache file, 4096-aligned.
    CHECK(reinterpret_cast<std::uintptr_t>(second->heights().data()) % 4096 == 0);
}

TEST_CASE("Cache: a touched source makes the cache stale and it is rebuilt", "[realdata]") {
    const std::string shared = dataFile("dem/geographic/elev.tif");
    if (shared.empty()) return;
    TempDir dir;
    const std::string source = copyOf(shared, dir);
    Warnings warnings;
    const OpenOptions options = cachedIn(dir, warnings);
    auto first = Dataset::open({source}, options);
    REQUIRE(first.ok());
    const std::string cachePath = first->info().cachePath;

    fs::last_write_time(source, fs::last_write_time(source) + std::chrono::seconds(5));
    auto rebuilt = Dataset::open({source}, options);
    REQUIRE(rebuilt.ok());
    CHECK_FALSE(rebuilt->info().cacheHit);
    CHECK(warnings.contains("cache " + cachePath + " was corrupt/stale, rebuilding"));
    CHECK(warnings.contains("stale"));
    requireSameData(first.value(), rebuilt.value());

    auto again = Dataset::open({source}, options);
    REQUIRE(again.ok());
    CHECK(again->info().cacheHit);
    CHECK_FALSE(hasTempFiles(*options.cacheDir));
}

TEST_CASE("Cache: a truncated or corrupted cache file is detected and rebuilt", "[realdata]") {
    const std::string source = dataFile("dem/projected/lf_elev_220_mt_hood_utm.tif");
    if (source.empty()) return;
    TempDir dir;
    Warnings warnings;
    const OpenOptions options = cachedIn(dir, warnings);
    OpenOptions memory = options;
    memory.useCache = false;
    auto reference = Dataset::open({source}, memory);
    REQUIRE(reference.ok());
    std::string cachePath;
    {
        auto first = Dataset::open({source}, options);
        REQUIRE(first.ok());
        cachePath = first->info().cachePath;
    }
    auto damage = [&](const std::string& how) {
        if (how == "truncated") {
            fs::resize_file(cachePath, fs::file_size(cachePath) / 2);
        } else {
            const auto offset = std::streamoff(how == "magic" ? 0 : how == "width" ? 16 : 300);
            std::fstream f(cachePath, std::ios::in | std::ios::out | std::ios::binary);
            f.seekg(offset);
            char c = 0;
            f.get(c);
            f.seekp(offset);
            f.put(char(c ^ 0x5a));
        }
    };
    for (const char* how : {"truncated", "magic", "width", "wkt"}) {
        SECTION(how) {
            damage(how);
            warnings.lines.clear();
            auto rebuilt = Dataset::open({source}, options);
            REQUIRE(rebuilt.ok());
            CHECK_FALSE(rebuilt->info().cacheHit);
            CHECK(warnings.contains("was corrupt/stale, rebuilding"));
            requireSameData(reference.value(), rebuilt.value());
            auto again = Dataset::open({source}, options);
            REQUIRE(again.ok());
            CHECK(again->info().cacheHit);
            CHECK_FALSE(hasTempFiles(*options.cacheDir));
        }
    }
}

TEST_CASE("Cache: no temporary file is left behind when preparing fails") {
    TempDir dir;
    const std::string tif = dir.file("truncated.tif");
    std::vector<float> values(512 * 512, 5.0f);
    const double gt[6] = {7, 0.001, 0, 45, 0, -0.001};
    writeGeoTiff(tif, 512, 512, values, 4326, gt);
    fs::resize_file(tif, fs::file_size(tif) / 2);
    Warnings warnings;
    const OpenOptions options = cachedIn(dir, warnings);
    auto ds = Dataset::open({tif}, options);
    REQUIRE_FALSE(ds.ok());
    CHECK(ds.error().find(tif) != std::string::npos);
    CHECK_FALSE(hasTempFiles(*options.cacheDir));
    for (const auto& e : fs::directory_iterator(*options.cacheDir))
        FAIL("left behind: " << e.path());
}

TEST_CASE("Cache: an unusable cache directory falls back to memory with a warning", "[realdata]") {
    const std::string source = dataFile("dem/geographic/elev.tif");
    if (source.empty()) return;
    TempDir dir;
    const std::string notADir = dir.file("a-file");
    std::ofstream(notADir) << "x";
    Warnings warnings;
    OpenOptions options;
    options.cacheDir = fs::path(notADir) / "cache";
    options.showProgress = false;
    options.warn = warnings.sink();
    auto ds = Dataset::open({source}, options);
    REQUIRE(ds.ok());
    CHECK(ds->info().cachePath.empty());
    CHECK(warnings.contains("is not writable"));
}

TEST_CASE("Cache: the default cache directory is $XDG_CACHE_HOME/terracast", "[realdata]") {
    const std::string source = dataFile("dem/geographic/elev.tif");
    if (source.empty()) return;
    TempDir dir;
    const char* old = std::getenv("XDG_CACHE_HOME");
    const std::string saved = old ? old : "";
    setenv("XDG_CACHE_HOME", dir.path().c_str(), 1);
    OpenOptions options;
    options.showProgress = false;
    auto ds = Dataset::open({source}, options);
    if (old)
        setenv("XDG_CACHE_HOME", saved.c_str(), 1);
    else
        unsetenv("XDG_CACHE_HOME");
    REQUIRE(ds.ok());
    CHECK(fs::path(ds->info().cachePath).parent_path() == dir.path() / "terracast");
}

TEST_CASE("CacheFile: header fields round-trip and a foreign fingerprint is stale") {
    TempDir dir;
    CacheMetadata meta;
    meta.width = 70;  // not a multiple of the tile size: padding must be NaN
    meta.height = 33;
    meta.pyramidTileLog2 = 3;
    meta.geoTransform = {500000, 30, 0, 5000000, 0, -30};
    meta.nodata = 32767;
    meta.crsWkt = "PROJCRS[\"test\"]";
    meta.fingerprint = "/data/a.tif\t1\t2\nGDAL test\n";
    meta.heightUnit = "m";
    meta.notes = "a.tif is in EPSG:1, warped to EPSG:2\n";
    const fs::path path = dir.path() / "x.tcache";
    {
        auto writer = CacheWriter::create(path, meta);
        REQUIRE(writer.ok());
        CHECK(fs::exists(writer->tempPath()));
        CHECK(writer->layout().samplesOffset % 4096 == 0);
        CHECK(writer->layout().pyramidOffset % 4096 == 0);
        float* samples = writer->samples();
        const int tilesX = HeightField::tilesAcross(meta.width);
        for (std::size_t k = 0; k < writer->layout().sampleCount; ++k)
            samples[k] = std::numeric_limits<float>::quiet_NaN();
        for (int j = 0; j < meta.height; ++j)
            for (int i = 0; i < meta.width; ++i)
                samples[HeightField::tiledIndex(i, j, tilesX)] = float(i * 1000 + j);
        const HeightField hf(meta.width, meta.height, samples);
        const auto layout = terracast::PyramidLayout::make(meta.width, meta.height, 3);
        const auto nodes = terracast::buildPyramidNodes(hf, layout);
        REQUIRE(nodes.size() == writer->layout().nodeCount);
        std::memcpy(writer->nodes(), nodes.data(), nodes.size() * sizeof(terracast::MinMax));
        meta.validCount = 70 * 33;
        meta.minHeight = 0;
        meta.maxHeight = 69032;
        REQUIRE(writer->commit(meta).ok());
        CHECK_FALSE(fs::exists(writer->tempPath()));
    }
    REQUIRE(fs::exists(path));
    auto file = CacheFile::map(path, meta.fingerprint, 3);
    REQUIRE(file.ok());
    const CacheMetadata& m = file->metadata();
    CHECK(m.width == 70);
    CHECK(m.height == 33);
    CHECK(m.geoTransform == meta.geoTransform);
    CHECK(m.nodata == 32767.0);
    CHECK(m.validCount == 70u * 33u);
    CHECK(m.maxHeight == 69032);
    CHECK(m.crsWkt == meta.crsWkt);
    CHECK(m.fingerprint == meta.fingerprint);
    CHECK(m.notes == meta.notes);
    CHECK(file->heights().at(69, 32) == 69032.0f);
    CHECK(file->pyramid().root().min == 0.0f);
    CHECK(file->pyramid().root().max == 69032.0f);

    auto stale = CacheFile::map(path, "something else", 3);
    REQUIRE_FALSE(stale.ok());
    CHECK(stale.error().find("stale") != std::string::npos);
    auto otherTiles = CacheFile::map(path, meta.fingerprint, 4);
    REQUIRE_FALSE(otherTiles.ok());
    auto missing = CacheFile::map(dir.path() / "none.tcache", meta.fingerprint, 3);
    REQUIRE_FALSE(missing.ok());
    CHECK(missing.error().find("none.tcache") != std::string::npos);
}

TEST_CASE("CacheFile: the name depends on the sources and tile size, not on their mtimes") {
    const auto a = terracast::io::cacheFilePath("/c", {"/data/a.tif"}, 4);
    CHECK(a == terracast::io::cacheFilePath("/c", {"/data/a.tif"}, 4));
    CHECK(a != terracast::io::cacheFilePath("/c", {"/data/b.tif"}, 4));
    CHECK(a != terracast::io::cacheFilePath("/c", {"/data/a.tif"}, 5));
    CHECK(a.filename().string().size() == 16 + std::string(".tcache").size());
    // fnv1a64 test vector: FNV-1a 64 of "a" is 0xaf63dc4c8601ec8c.
    CHECK(terracast::io::fnv1a64("a") == 0xaf63dc4c8601ec8cull);
}
