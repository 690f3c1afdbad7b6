// libFuzzer target: the DEM loader (Dataset::open, no cache) on an in-memory file
// (GDAL /vsimem/), then the CPU ray caster and shading on what it accepts.
// Grids over 4 M samples are skipped (a memory limit of the harness, not of
// terracast: the hostile-input suite covers huge declared sizes).

#include <cstdint>
#include <vector>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_vsi.h>
#include <gdal.h>

#include <terracast/io/Dataset.h>
#include <terracast/io/GdalError.h>

#include "FuzzSupport.h"

using namespace terracast;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    io::ensureGdalRegistered();
    CPLSetErrorHandler(CPLQuietErrorHandler);
    CPLSetConfigOption("GDAL_CACHEMAX", "32");
    CPLSetConfigOption("GDAL_NUM_THREADS", "1");
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const char* kName = "/vsimem/fuzz/dem.tif";
    std::vector<GByte> bytes(data, data + size);
    VSIFCloseL(VSIFileFromMemBuffer(kName, bytes.data(), vsi_l_offset(bytes.size()), FALSE));
    bool small = false;
    if (GDALDatasetH probe = GDALOpenEx(kName, GDAL_OF_RASTER, nullptr, nullptr, nullptr)) {
        small = double(GDALGetRasterXSize(probe)) * double(GDALGetRasterYSize(probe)) <= 4e6;
        GDALClose(probe);
    }
    if (small) {
        io::OpenOptions options;
        options.useCache = false;
        options.showProgress = false;
        auto dataset = io::Dataset::open({kName}, options);
        if (dataset) {
            const io::DatasetInfo& info = dataset->info();
            fuzz::castTinyFrame(dataset->terrain(1.0), info.minHeight, info.maxHeight);
            (void)dataset->heightAt(0.5 * (info.extentLonLat[0] + info.extentLonLat[2]),
                                    0.5 * (info.extentLonLat[1] + info.extentLonLat[3]));
        }
    }
    VSIUnlink(kName);
    return 0;
}
