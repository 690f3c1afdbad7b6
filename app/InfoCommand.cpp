#include <cstdio>
#include <memory>

#include <terracast/core/Voids.h>

#include <nlohmann/json.hpp>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

constexpr int kLargestVoids = 5;

/// (lon, lat) of grid position (i, j).
glm::dvec2 lonLatOfGrid(const io::Dataset& ds, double i, double j) {
    const glm::dvec3 w = ds.gridFrame(1.0).worldFromGrid({i, j, 0.0});
    const glm::dvec3 llh = ds.geo().lonLatHeightFromWorld(w);
    return {llh.x, llh.y};
}

nlohmann::json voidsJson(const io::Dataset& ds, const VoidSummary& voids) {
    nlohmann::json j;
    j["samples"] = voids.holeSamples;
    j["regions"] = voids.regions;
    j["interior_regions"] = voids.interiorRegions;
    j["largest"] = nlohmann::json::array();
    for (const VoidRegion& r : voids.largest) {
        const glm::dvec2 c = lonLatOfGrid(ds, 0.5 * (r.minI + r.maxI), 0.5 * (r.minJ + r.maxJ));
        j["largest"].push_back({{"samples", r.samples},
                                {"centre_lon", c.x},
                                {"centre_lat", c.y},
                                {"grid_box", {r.minI, r.minJ, r.maxI, r.maxJ}},
                                {"touches_border", r.touchesBorder}});
    }
    return j;
}

void printVoids(const io::Dataset& ds, const VoidSummary& voids) {
    if (voids.regions == 0) {
        std::printf("voids        none\n");
        return;
    }
    std::printf("voids        %llu region%s, %llu samples (%llu inside the data, %llu reaching "
                "the border); --fill-voids fills them\n",
                static_cast<unsigned long long>(voids.regions), voids.regions == 1 ? "" : "s",
                static_cast<unsigned long long>(voids.holeSamples),
                static_cast<unsigned long long>(voids.interiorRegions),
                static_cast<unsigned long long>(voids.regions - voids.interiorRegions));
    for (const VoidRegion& r : voids.largest) {
        const glm::dvec2 c = lonLatOfGrid(ds, 0.5 * (r.minI + r.maxI), 0.5 * (r.minJ + r.maxJ));
        std::printf("             %llu samples around lat %.5f, lon %.5f (samples %d..%d x "
                    "%d..%d)%s\n",
                    static_cast<unsigned long long>(r.samples), c.y, c.x, r.minI, r.maxI, r.minJ,
                    r.maxJ, r.touchesBorder ? ", reaching the border" : "");
    }
}

nlohmann::json infoJson(const io::DatasetInfo& info) {
    nlohmann::json j;
    j["sources"] = info.sources;
    j["width"] = info.width;
    j["height"] = info.height;
    j["crs"] = info.hasCrs ? nlohmann::json(info.crsName) : nlohmann::json(nullptr);
    j["epsg"] = info.epsg ? nlohmann::json(*info.epsg) : nlohmann::json(nullptr);
    j["geographic"] = info.geographicCrs;
    j["geotransform"] = info.geoTransform;
    j["pixel_size"] = {info.pixelSizeX, info.pixelSizeY};
    j["extent_crs"] = info.extentCrs;
    j["extent_lonlat"] = info.extentLonLat;
    j["min_height"] = info.minHeight;
    j["max_height"] = info.maxHeight;
    j["height_unit"] = info.heightUnit;
    j["nodata"] = info.nodata ? nlohmann::json(*info.nodata) : nlohmann::json(nullptr);
    j["nodata_fraction"] = info.nodataFraction;
    j["cache"] = info.cachePath.empty() ? nlohmann::json(nullptr) : nlohmann::json(info.cachePath);
    j["cache_hit"] = info.cacheHit;
    j["prepare_seconds"] = info.prepareSeconds;
    return j;
}

void printText(const io::DatasetInfo& info) {
    std::printf("dataset      %s", info.sources.empty() ? "" : info.sources.front().c_str());
    if (info.sources.size() > 1) std::printf(" (+%zu more)", info.sources.size() - 1);
    std::printf("\nsize         %d x %d samples (%.2f M)\n", info.width, info.height,
                double(info.width) * double(info.height) / 1e6);
    if (info.hasCrs) {
        std::printf("crs          %s", info.crsName.c_str());
        if (info.epsg) std::printf(" (EPSG:%d)", *info.epsg);
        std::printf(", %s\n", info.geographicCrs ? "geographic" : "projected");
    } else {
        std::printf("crs          none (pixel units)\n");
    }
    const char* unit = info.geographicCrs ? "deg" : (info.hasCrs ? "m" : "px");
    std::printf("pixel size   %.9g x %.9g %s\n", info.pixelSizeX, info.pixelSizeY, unit);
    std::printf("extent (crs) x %.9g .. %.9g, y %.9g .. %.9g\n", info.extentCrs[0],
                info.extentCrs[2], info.extentCrs[1], info.extentCrs[3]);
    if (info.hasCrs)
        std::printf("extent (lon/lat) lon %.6f .. %.6f, lat %.6f .. %.6f\n", info.extentLonLat[0],
                    info.extentLonLat[2], info.extentLonLat[1], info.extentLonLat[3]);
    std::printf("height       %.6g .. %.6g %s\n", info.minHeight, info.maxHeight,
                info.heightUnit.c_str());
    if (info.nodata)
        std::printf("nodata       %.9g, %.3f %% of samples are holes\n", *info.nodata,
                    100.0 * info.nodataFraction);
    else
        std::printf("nodata       none declared, %.3f %% of samples are holes (NaN)\n",
                    100.0 * info.nodataFraction);
    if (info.cachePath.empty())
        std::printf("cache        none (in memory)\n");
    else
        std::printf("cache        %s (%s)\n", info.cachePath.c_str(),
                    info.cacheHit ? "mapped" : "built");
    std::printf("prepared in  %.3f s\n", info.prepareSeconds);
}

}  // namespace

void addInfoCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("info", "describe the dataset some DEM files form");
    auto dataset = std::make_shared<DatasetOptions>();
    auto json = std::make_shared<bool>(false);
    dataset->add(*cmd);
    cmd->add_flag("--json", *json, "print JSON");
    cmd->callback([dataset, json] {
        const io::Dataset ds = dataset->open();
        const VoidSummary voids = summarizeVoids(ds.heights(), kLargestVoids);
        if (*json) {
            nlohmann::json j = infoJson(ds.info());
            j["voids"] = voidsJson(ds, voids);
            std::printf("%s\n", j.dump(2).c_str());
        } else {
            printText(ds.info());
            printVoids(ds, voids);
        }
    });
}

}  // namespace terracast::app
