// terracast ortho: the terrain seen straight down as an RGBA GeoTIFF (io::renderOrtho).
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include <terracast/core/Timing.h>
#include <terracast/io/GeoTiffWriter.h>
#include <terracast/io/OrthoGrid.h>
#include <terracast/io/OrthoRender.h>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

struct OrthoOptions {
    DatasetOptions dataset;
    ImageryFlags imagery;
    std::string output;
    std::optional<double> crsUnitsPerPixel;
    std::string extent;
    std::string targetCrs;
    ShadingFlags shading;
    double exaggeration = 1;
    std::string traversal = "pyramid";
    bool stats = false;
};

void run(const OrthoOptions& o) {
    o.shading.validate();
    if (!(std::isfinite(o.exaggeration) && o.exaggeration > 0.0 && o.exaggeration <= 1000.0))
        throw UserError{"--exaggeration must be in (0, 1000]"};
    io::OrthoRequest request;
    request.exaggeration = o.exaggeration;
    if (o.traversal == "grid")
        request.traversal = Traversal::Grid;
    else if (o.traversal != "pyramid")
        throw UserError{"--traversal '" + o.traversal + "': expected grid or pyramid"};
    orUserError(io::checkGeoTiffPath(o.output));
    io::OrthoGridRequest gridRequest;
    gridRequest.crsUnitsPerPixel = o.crsUnitsPerPixel;
    gridRequest.targetCrs = o.targetCrs;
    if (!o.extent.empty()) {
        const auto v = parseNumbers(o.extent, "--extent");
        if (v.size() != 4)
            throw UserError{"--extent '" + o.extent + "': expected xmin,ymin,xmax,ymax"};
        gridRequest.extent = std::array<double, 4>{v[0], v[1], v[2], v[3]};
    }

    const auto start = SteadyClock::now();
    const io::Dataset dataset = o.dataset.open();
    request.grid = orUserError(io::orthoGridFor(dataset, gridRequest));
    const io::DrapedImagery imagery = o.imagery.load(dataset);
    if (o.stats) printImageryStats(imagery);
    request.shading = o.shading.base(dataset.info());
    o.imagery.apply(imagery, request.shading);
    const io::OrthoStats stats = orUserError(io::renderOrtho(dataset, request, o.output));
    if (o.stats) {
        const io::OrthoGrid& grid = request.grid;
        const TraversalStats& t = stats.cast.traversal;
        std::fprintf(stderr,
                     "ortho %dx%d (%s grid), %.1f %% on the terrain; cast %.1f ms, shade %.1f ms, "
                     "total %.3f s; cells/ray %.2f\n",
                     grid.width, grid.height, grid.demGrid ? "the DEM's" : "custom",
                     100.0 * double(stats.covered) / (double(grid.width) * double(grid.height)),
                     stats.cast.castMs, stats.shadeMs, secondsSince(start),
                     t.rays ? double(t.cellsVisited) / double(t.rays) : 0.0);
    }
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
    cmd->add_option("--resolution", o->crsUnitsPerPixel,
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
