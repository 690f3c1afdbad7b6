// terracast_castcost: replays a frame dumped by `terracast bench --dump-frames DIR`
// through castFrame, with nothing but terracast_core and TBB: no GDAL, no GL. It
// exists so that `valgrind --tool=callgrind` can count the instructions of the CPU
// cast per ray (GDAL's libhwy stops valgrind at load), and so that per-ray cost can
// be judged on a busy machine where wall-clock times are noise.
//
//   terracast_castcost DIR CAMERA MODE [FRAMES]
//     MODE: grid, pyramid, raster (grid walk from DIR/CAMERA.start.f32) or
//           raster+pyramid (pyramid walk from it)
// Prints rays, cells/ray, cells/pixel and the median cast time.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <terracast/core/FrameCast.h>

namespace {

using namespace terracast;

[[noreturn]] void fail(const std::string& message) {
    std::fprintf(stderr, "terracast_castcost: %s\n", message.c_str());
    std::exit(1);
}

/// The fixed-size prefix of a cache header (io/CacheFile.h: the layout of format 2).
struct CachePrefix {
    char magic[8];
    std::uint32_t version, headerBytes;
    std::int32_t width, height, sampleTileLog2, pyramidTileLog2;
    std::uint64_t nodeCount;
    double geoTransform[6];
    std::uint32_t hasNodata, zero;
    double nodata;
    std::uint64_t validCount;
    double minHeight, maxHeight;
    std::uint64_t samplesOffset, pyramidOffset, checksumOffset, checksumBlockBytes, fileBytes;
};
static_assert(sizeof(CachePrefix) == 168);

/// Maps a cache file read-only; the Terrain views point into the mapping.
Terrain mapCache(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) fail(path + ": cannot open");
    struct stat st {};
    if (::fstat(fd, &st) != 0 || std::size_t(st.st_size) < sizeof(CachePrefix))
        fail(path + ": too short");
    void* base = ::mmap(nullptr, std::size_t(st.st_size), PROT_READ, MAP_SHARED, fd, 0);
    ::close(fd);
    if (base == MAP_FAILED) fail(path + ": mmap failed");
    CachePrefix h;
    std::memcpy(&h, base, sizeof h);
    if (std::memcmp(h.magic, "TRCCACHE", 8) != 0 || h.version != 2 ||
        h.sampleTileLog2 != HeightField::kTileLog2 || h.fileBytes != std::uint64_t(st.st_size))
        fail(path + ": not a terracast cache of format 2");
    const auto* bytes = static_cast<const char*>(base);
    Terrain t;
    t.heights =
        HeightField(h.width, h.height, reinterpret_cast<const float*>(bytes + h.samplesOffset));
    PyramidLayout layout = PyramidLayout::make(h.width, h.height, h.pyramidTileLog2);
    if (layout.nodeCount != h.nodeCount) fail(path + ": pyramid node count does not match");
    t.pyramid =
        MinMaxPyramid(std::move(layout), reinterpret_cast<const MinMax*>(bytes + h.pyramidOffset));
    return t;
}

glm::dvec3 vec3(const nlohmann::json& j) { return {j[0].get<double>(), j[1], j[2]}; }

}  // namespace

int main(int argc, char** argv) {
    if (argc < 4 || argc > 5)
        fail("usage: terracast_castcost DIR CAMERA grid|pyramid|raster|raster+pyramid [FRAMES]");
    const std::string dir = argv[1], name = argv[2], mode = argv[3];
    const int frames = argc == 5 ? std::max(1, std::atoi(argv[4])) : 1;
    std::ifstream in(dir + "/" + name + ".json");
    if (!in) fail(dir + "/" + name + ".json: cannot read");
    const nlohmann::json j = nlohmann::json::parse(in);

    Terrain terrain = mapCache(j["cache"].get<std::string>());
    const auto& f = j["frame"];
    terrain.frame.xyFromGrid = glm::dmat2(f["xy_from_grid"][0].get<double>(), f["xy_from_grid"][1],
                                          f["xy_from_grid"][2], f["xy_from_grid"][3]);
    terrain.frame.xyOffset = glm::dvec2(f["xy_offset"][0].get<double>(), f["xy_offset"][1]);
    terrain.frame.exaggeration = f["exaggeration"];
    const auto& c = j["camera"];
    Camera camera;
    camera.position = vec3(c["position"]);
    camera.forward = vec3(c["forward"]);
    camera.right = vec3(c["right"]);
    camera.up = vec3(c["up"]);
    camera.fovYDeg = c["fov_y_deg"];
    camera.width = c["width"];
    camera.height = c["height"];

    CastOptions options;
    options.traversal = (mode == "grid" || mode == "raster") ? Traversal::Grid : Traversal::Pyramid;
    std::vector<float> start;
    if (mode == "raster" || mode == "raster+pyramid") {
        start.resize(std::size_t(camera.width) * std::size_t(camera.height));
        std::ifstream s(dir + "/" + name + ".start.f32", std::ios::binary);
        if (!s.read(reinterpret_cast<char*>(start.data()),
                    std::streamsize(start.size() * sizeof(float))))
            fail(dir + "/" + name + ".start.f32: missing or short (dump raster+pyramid)");
        options.startDistance = start;
    } else if (mode != "grid" && mode != "pyramid") {
        fail("unknown mode '" + mode + "'");
    }
    std::vector<double> ms;
    CastStats stats;
    for (int k = 0; k < frames; ++k) {
        castFrame(terrain, camera, options, &stats);
        ms.push_back(stats.castMs);
    }
    std::sort(ms.begin(), ms.end());
    const TraversalStats& t = stats.traversal;
    const double pixels = double(camera.width) * double(camera.height);
    std::printf(
        "%s %s: %llu rays, %.3f cells/ray, %.3f cells/pixel, %.3f nodes/ray, "
        "cast %.1f ms (median of %d)\n",
        name.c_str(), mode.c_str(), static_cast<unsigned long long>(t.rays),
        t.rays ? double(t.cellsVisited) / double(t.rays) : 0.0, double(t.cellsVisited) / pixels,
        t.rays ? double(t.nodesVisited) / double(t.rays) : 0.0, ms[ms.size() / 2], frames);
    return 0;
}
