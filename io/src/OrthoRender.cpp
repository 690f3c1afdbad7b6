#include <terracast/io/OrthoRender.h>

#include <algorithm>
#include <string>
#include <vector>

#include <terracast/core/Timing.h>
#include <terracast/core/World.h>
#include <terracast/io/GeoTiffWriter.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/Progress.h>

namespace terracast::io {

Result<OrthoStats> renderOrtho(const Dataset& dataset, const OrthoRequest& request,
                               const std::filesystem::path& output) {
    using R = Result<OrthoStats>;
    const DatasetInfo& info = dataset.info();
    const OrthoGrid& grid = request.grid;
    auto mapper = OrthoMapper::create(dataset, grid);
    if (!mapper) return R::failure(mapper.error());
    const Terrain terrain = dataset.terrain(request.exaggeration, EarthModel{false, 0.0});
    const World world = dataset.world(terrain);

    ShadingOptions shading = request.shading;
    shading.hazeMeters = 0;  // seen from straight above: no aerial perspective
    const GridFrame frame = terrain.frame;
    const glm::dvec3 centre = frame.worldFromGrid(
        {0.5 * (info.width - 1), 0.5 * (info.height - 1), 0.5 * (info.minHeight + info.maxHeight)});
    const glm::dvec3 llh = dataset.geo().lonLatHeightFromWorld(
        {centre.x, centre.y, 0.5 * (info.minHeight + info.maxHeight)});
    const LocalAxes axes = world.axesAt(llh);
    shading.north = axes.north;
    shading.east = axes.east;

    auto writer =
        RgbaGeoTiffWriter::create(output, grid.width, grid.height, grid.geoTransform, grid.crsWkt);
    if (!writer) return R::failure(writer.error());

    // Strips of rows: positions (one thread: OGR), then cast and shade (all cores).
    const int w = grid.width, h = grid.height;
    const int strip = std::max(1, std::min(h, int((1 << 20) / std::max(1, w))));
    std::vector<glm::dvec2> positions(std::size_t(w) * std::size_t(strip));
    std::vector<glm::dvec2> row;
    std::vector<std::uint8_t> rgba;
    OrthoStats stats;
    Progress progress("terracast: ortho " + output.string(), request.showProgress);
    for (int row0 = 0; row0 < h; row0 += strip) {
        const int rows = std::min(strip, h - row0);
        for (int r = 0; r < rows; ++r) {
            mapper->demGridOfRow(row0 + r, row);
            std::copy(row.begin(), row.end(), positions.begin() + std::ptrdiff_t(r) * w);
        }
        auto at = [&](int x, int y) {
            return positions[std::size_t(y) * std::size_t(w) + std::size_t(x)];
        };
        CastStats cast;
        const HitBuffer hits = castOrtho(terrain, w, rows, at, request.traversal, &cast);
        stats.cast.traversal += cast.traversal;
        stats.cast.castMs += cast.castMs;
        const auto shadeStart = SteadyClock::now();
        const PixelRays rays{[&](int x, int y) { return orthoRay(terrain, at(x, y)); },
                             [](int, int) { return glm::dvec3(0.0, 0.0, -1.0); }, 0.0, {}};
        const RgbImage image = shadeHits(terrain, rays, hits, shading);
        rgba.assign(std::size_t(w) * std::size_t(rows) * 4, 0);
        for (std::size_t p = 0; p < hits.hits.size(); ++p) {
            if (!hits.hits[p].valid()) continue;  // outside the DEM or a hole: transparent
            ++stats.covered;
            rgba[4 * p + 0] = image.rgb[3 * p + 0];
            rgba[4 * p + 1] = image.rgb[3 * p + 1];
            rgba[4 * p + 2] = image.rgb[3 * p + 2];
            rgba[4 * p + 3] = 255;
        }
        stats.shadeMs += 1000.0 * secondsSince(shadeStart);
        if (auto ok = writer->writeRows(row0, rows, rgba.data()); !ok)
            return R::failure(ok.error());
        progress.update(double(row0 + rows) / double(h));
    }
    // Nothing cast from a cache that was truncated or rewritten meanwhile is kept.
    if (auto ok = checkMappedFiles(); !ok) return R::failure(ok.error());
    if (auto ok = writer->commit(); !ok) return R::failure(ok.error());
    return stats;
}

}  // namespace terracast::io
