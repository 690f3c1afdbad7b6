// terracast_castcost: replays a frame dumped by `terracast bench --dump-frames DIR`
// through castFrame, with nothing but terracast_core, terracast_files and TBB: no
// GDAL, no GL. It exists so that `valgrind --tool=callgrind` can count the
// instructions of the CPU cast per ray (GDAL's libhwy stops valgrind at load), and so
// that per-ray cost can be judged on a busy machine where wall-clock times are noise.
//
//   terracast_castcost DIR CAMERA MODE [FRAMES]
//     MODE: grid, pyramid, raster (grid walk from DIR/CAMERA.start.f32) or
//           raster+pyramid (pyramid walk from it)
// Prints rays, cells/ray, cells/pixel and the median cast time.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <terracast/bench/FrameDump.h>
#include <terracast/core/FrameCast.h>
#include <terracast/io/CacheFile.h>

namespace {

using namespace terracast;

[[noreturn]] void fail(const std::string& message) {
    std::fprintf(stderr, "terracast_castcost: %s\n", message.c_str());
    std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 4 || argc > 5)
        fail("usage: terracast_castcost DIR CAMERA grid|pyramid|raster|raster+pyramid [FRAMES]");
    const std::string dir = argv[1], name = argv[2], mode = argv[3];
    const int frames = argc == 5 ? std::max(1, std::atoi(argv[4])) : 1;
    const bool raster = mode == "raster" || mode == "raster+pyramid";
    if (!raster && mode != "grid" && mode != "pyramid") fail("unknown mode '" + mode + "'");

    auto dump = bench::readFrameDump(dir, name, raster);
    if (!dump) fail(dump.error());
    // The cache is mapped and checked as the viewer maps it (CacheFile), whatever
    // sources it was built from.
    auto cache = io::CacheFile::mapAnySources(dump->cachePath);
    if (!cache) fail(cache.error());
    Terrain terrain;
    terrain.heights = cache->heights();
    terrain.pyramid = cache->pyramid();
    terrain.frame = dump->frame;
    const Camera& camera = dump->camera;

    CastOptions options;
    options.traversal = (mode == "grid" || mode == "raster") ? Traversal::Grid : Traversal::Pyramid;
    if (raster) options.startDistance = dump->startDistance;
    std::vector<double> ms;
    CastStats stats;
    HitBuffer hits;                      // kept from cast to cast, as the frame loop keeps its own
    for (int k = 0; k <= frames; ++k) {  // the first makes the buffers
        castFrame(terrain, camera, options, hits, &stats);
        if (k > 0) ms.push_back(stats.castMs);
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
