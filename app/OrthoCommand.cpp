// terracast ortho: the terrain seen straight down (orthographic), one ray per output
// pixel centre through the same exact caster as render, as an RGBA GeoTIFF.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include <terracast/core/Shading.h>
#include <terracast/io/GeoTiffWriter.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/OrthoGrid.h>
#include <terracast/io/Progress.h>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

struct OrthoOptions {
    DatasetOptions dataset;
    ImageryOptions imagery;
    std::string output;
    std::optional<double> resolution;
    std::string extent;
    std::string targetCrs;
    ShadingFlags shading;
    double exaggeration = 1;
    std::string traversal = "pyramid";
    bool stats = false;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void run(const OrthoOptions& o) {
    o.shading.validate();
    if (!(std::isfinite(o.exaggeration) && o.exaggeration > 0.0 && o.exaggeration <= 1000.0))
        throw UserError{"--exaggeration must be in (0, 1000]"};
    Traversal traversal = Traversal::Pyramid;
    if (o.traversal == "grid")
        traversal = Traversal::Grid;
    else if (o.traversal != "pyramid")
        throw UserError{"--traversal '" + o.traversal + "': expected grid or pyramid"};
    if (auto ok = io::checkGeoTiffPath(o.output); !ok) throw UserError{ok.error()};
    io::OrthoGridRequest request;
    request.resolution = o.resolution;
    request.targetCrs = o.targetCrs;
    if (!o.extent.empty()) {
        const auto v = parseNumbers(o.extent, "--extent");
        if (v.size() != 4)
            throw UserError{"--extent '" + o.extent + "': expected xmin,ymin,xmax,ymax"};
        request.extent = std::array<double, 4>{v[0], v[1], v[2], v[3]};
    }

    const auto start = std::chrono::steady_clock::now();
    const io::Dataset dataset = o.dataset.open();
    const io::DatasetInfo& info = dataset.info();
    auto grid = io::orthoGridFor(dataset, request);
    if (!grid) throw UserError{grid.error()};
    auto mapper = io::OrthoMapper::create(dataset, grid.value());
    if (!mapper) throw UserError{mapper.error()};
    const io::Imagery imagery = o.imagery.load(dataset);
    if (o.stats) printImageryStats(imagery);
    // Straight down in grid space is along the ellipsoid normal on the round Earth
    // too (a normal keeps its longitude and latitude), so the map frame's terrain
    // casts the same rays; its hillshade is the map's, as gdaldem's.
    const Terrain terrain = dataset.terrain(o.exaggeration, EarthModel{false, 0.0});
    const World world = dataset.world(terrain);

    ShadingOptions shading = o.shading.base(info);
    shading.hazeMeters = 0;  // seen from straight above: no aerial perspective
    const GridFrame frame = terrain.frame;
    const glm::dvec3 centre = frame.worldFromGrid(
        {0.5 * (info.width - 1), 0.5 * (info.height - 1), 0.5 * (info.minHeight + info.maxHeight)});
    const glm::dvec3 llh = dataset.geo().lonLatHeightFromWorld(
        {centre.x, centre.y, 0.5 * (info.minHeight + info.maxHeight)});
    const LocalAxes axes = world.axesAt(llh);
    shading.north = axes.north;
    shading.east = axes.east;
    o.imagery.apply(imagery, shading);

    auto writer = io::RgbaGeoTiffWriter::create(o.output, grid->width, grid->height,
                                                grid->geoTransform, grid->crsWkt);
    if (!writer) throw UserError{writer.error()};

    // Strips of rows: positions (one thread: OGR), then cast and shade (all cores).
    const int w = grid->width, h = grid->height;
    const int strip = std::max(1, std::min(h, int((1 << 20) / std::max(1, w))));
    std::vector<glm::dvec2> positions(std::size_t(w) * std::size_t(strip));
    std::vector<glm::dvec2> row;
    std::vector<std::uint8_t> rgba;
    CastStats total;
    double castMs = 0, shadeMs = 0;
    std::uint64_t covered = 0;
    io::Progress progress("terracast: ortho " + o.output, true);
    for (int row0 = 0; row0 < h; row0 += strip) {
        const int rows = std::min(strip, h - row0);
        for (int r = 0; r < rows; ++r) {
            mapper->demGridOfRow(row0 + r, row);
            std::copy(row.begin(), row.end(), positions.begin() + std::ptrdiff_t(r) * w);
        }
        CastStats stats;
        const HitBuffer hits = castOrtho(
            terrain, w, rows,
            [&](int x, int y) {
                return positions[std::size_t(y) * std::size_t(w) + std::size_t(x)];
            },
            traversal, &stats);
        total.traversal += stats.traversal;
        castMs += stats.castMs;
        const auto shadeStart = std::chrono::steady_clock::now();
        const PixelRays rays{[&](int x, int y) {
                                 return orthoRay(
                                     terrain,
                                     positions[std::size_t(y) * std::size_t(w) + std::size_t(x)]);
                             },
                             [](int, int) { return glm::dvec3(0.0, 0.0, -1.0); }};
        const RgbImage image = shadeHits(terrain, rays, hits, shading);
        rgba.assign(std::size_t(w) * std::size_t(rows) * 4, 0);
        for (std::size_t p = 0; p < hits.hits.size(); ++p) {
            if (!hits.hits[p].valid()) continue;  // outside the DEM or a hole: transparent
            ++covered;
            rgba[4 * p + 0] = image.rgb[3 * p + 0];
            rgba[4 * p + 1] = image.rgb[3 * p + 1];
            rgba[4 * p + 2] = image.rgb[3 * p + 2];
            rgba[4 * p + 3] = 255;
        }
        shadeMs += 1000.0 * secondsSince(shadeStart);
        if (auto ok = writer->writeRows(row0, rows, rgba.data()); !ok) throw UserError{ok.error()};
        progress.update(double(row0 + rows) / double(h));
    }
    // Nothing cast from a cache that was truncated or rewritten meanwhile is kept.
    if (auto ok = io::checkMappedFiles(); !ok) throw UserError{ok.error()};
    if (auto ok = writer->commit(); !ok) throw UserError{ok.error()};
    if (o.stats)
        std::fprintf(stderr,
                     "ortho %dx%d (%s grid), %.1f %% on the terrain; cast %.1f ms, shade %.1f ms, "
                     "total %.3f s; cells/ray %.2f\n",
                     w, h, grid->demGrid ? "the DEM's" : "custom",
                     100.0 * double(covered) / (double(w) * double(h)), castMs, shadeMs,
                     secondsSince(start),
                     total.traversal.rays
                         ? double(total.traversal.cellsVisited) / double(total.traversal.rays)
                         : 0.0);
    std::printf("%s\n", o.output.c_str());
}

}  // namespace

void addOrthoCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "ortho", "render the terrain straight down as an RGBA GeoTIFF (an orthographic map)");
    auto o = std::make_shared<OrthoOptions>();
    o->dataset.add(*cmd);
    o->imagery.add(*cmd);
    cmd->add_option("-o,--output", o->output, "GeoTIFF file (.tif)")->required();
    cmd->add_option("--resolution", o->resolution,
                    "pixel size in output CRS units (default: the DEM's)");
    cmd->add_option("--extent", o->extent,
                    "xmin,ymin,xmax,ymax in the output CRS (default: the DEM's extent)");
    cmd->add_option("--t_srs", o->targetCrs,
                    "output CRS: EPSG:code, WKT or PROJ string (default: the DEM's)");
    o->shading.add(*cmd);
    cmd->add_option("--exaggeration", o->exaggeration, "vertical exaggeration (hillshade)")
        ->capture_default_str();
    cmd->add_option("--traversal", o->traversal, "grid | pyramid")->capture_default_str();
    cmd->add_flag("--stats", o->stats, "print timings");
    cmd->callback([o] { run(*o); });
}

}  // namespace terracast::app
