#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

namespace {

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
        if (*json)
            std::printf("%s\n", infoJson(ds.info()).dump(2).c_str());
        else
            printText(ds.info());
    });
}

}  // namespace terracast::app
