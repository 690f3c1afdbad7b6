// libFuzzer target: the cache file reader (CacheFile::map) on arbitrary bytes, and
// the CPU ray caster on whatever it accepts. The header checksum is fixed up before
// mapping so that mutations reach the field checks behind it.
//
// TERRACAST_FUZZ_SEED_DIR=dir ./fuzz_cache_reader writes the seed corpus and exits.

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include <terracast/core/MinMaxPyramid.h>
#include <terracast/io/CacheFile.h>
#include <terracast/io/SourceFingerprint.h>

#include "FuzzSupport.h"

using namespace terracast;

namespace {

constexpr const char* kFingerprint = "fuzz";

void writeSeed(const std::filesystem::path& path, int width, int height, int pyramidTileLog2,
               bool holes) {
    io::CacheMetadata meta;
    meta.width = width;
    meta.height = height;
    meta.pyramidTileLog2 = pyramidTileLog2;
    meta.geoTransform = {500000, 30, 0, 5000000, 0, -30};
    meta.crsWkt = holes ? "" : "LOCAL_CS[\"fuzz\"]";
    meta.fingerprint = kFingerprint;
    if (holes) meta.nodata = -9999.0;
    auto writer = io::CacheWriter::create(path, meta);
    if (!writer) std::abort();
    const std::size_t count = HeightField::tiledSampleCount(width, height);
    float* samples = writer->samples();
    for (std::size_t k = 0; k < count; ++k) samples[k] = std::numeric_limits<float>::quiet_NaN();
    const int tilesX = HeightField::tilesAcross(width);
    meta.minHeight = 1e30;
    meta.maxHeight = -1e30;
    for (int j = 0; j < height; ++j)
        for (int i = 0; i < width; ++i) {
            float h = float(100 + 10 * i + 7 * j);
            if (holes && (i + j) % 3 == 0) h = std::numeric_limits<float>::quiet_NaN();
            samples[HeightField::tiledIndex(i, j, tilesX)] = h;
            if (h == h) {
                ++meta.validCount;
                meta.minHeight = std::min(meta.minHeight, double(h));
                meta.maxHeight = std::max(meta.maxHeight, double(h));
            }
        }
    const HeightField written(width, height, writer->samples());
    const auto nodes =
        buildPyramidNodes(written, PyramidLayout::make(width, height, pyramidTileLog2));
    std::memcpy(writer->nodes(), nodes.data(), nodes.size() * sizeof(MinMax));
    if (!writer->commit(meta)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    if (const char* dir = std::getenv("TERRACAST_FUZZ_SEED_DIR")) {
        std::filesystem::create_directories(dir);
        writeSeed(std::filesystem::path(dir) / "plain_5x4.bin", 5, 4, 1, false);
        writeSeed(std::filesystem::path(dir) / "holes_9x3.bin", 9, 3, 2, true);
        writeSeed(std::filesystem::path(dir) / "tall_2x40.bin", 2, 40, 4, false);
        std::exit(0);
    }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::vector<std::uint8_t> bytes(data, data + size);
    int pyramidTileLog2 = 0;
    if (size >= 32) {
        std::uint32_t headerBytes = 0;
        std::memcpy(&headerBytes, bytes.data() + 12, 4);
        if (headerBytes >= 32 && headerBytes <= size) {
            const std::uint64_t sum = io::cacheHash64(bytes.data(), headerBytes - 8);
            std::memcpy(bytes.data() + headerBytes - 8, &sum, 8);
        }
        std::int32_t log2 = 0;
        std::memcpy(&log2, bytes.data() + 28, 4);
        if (log2 >= 0 && log2 <= 12) pyramidTileLog2 = log2;
    }
    const std::string path = fuzz::inputFile(bytes.data(), bytes.size(), ".bin");
    auto mapped = io::CacheFile::map(path, kFingerprint, pyramidTileLog2);
    if (!mapped) return 0;
    const io::CacheMetadata& meta = mapped->metadata();
    const Terrain terrain{mapped->heights(), mapped->pyramid(), GridFrame{}};
    fuzz::castTinyFrame(terrain, meta.minHeight, meta.maxHeight);
    return 0;
}
