#include "IoSupport.h"

#include <sys/mman.h>
#include <unistd.h>

#include <utility>

#include <vector>

#include <cpl_conv.h>
#include <gdal.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/Mosaic.h>

namespace terracast::io::detail {

namespace fs = std::filesystem;

std::string toWkt(const OGRSpatialReference& srs) {
    char* wkt = nullptr;
    const char* const options[] = {"FORMAT=WKT2_2019", "MULTILINE=NO", nullptr};
    srs.exportToWkt(&wkt, options);
    std::string out = wkt ? wkt : "";
    CPLFree(wkt);
    return out;
}

AnonymousMemory::AnonymousMemory(std::size_t bytes) {
    void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED) return;
    _data = p;
    _bytes = bytes;
}

AnonymousMemory::AnonymousMemory(AnonymousMemory&& o) noexcept
    : _data(std::exchange(o._data, nullptr)), _bytes(std::exchange(o._bytes, 0)) {}

AnonymousMemory& AnonymousMemory::operator=(AnonymousMemory&& o) noexcept {
    if (this != &o) {
        if (_data) ::munmap(_data, _bytes);
        _data = std::exchange(o._data, nullptr);
        _bytes = std::exchange(o._bytes, 0);
    }
    return *this;
}

AnonymousMemory::~AnonymousMemory() {
    if (_data) ::munmap(_data, _bytes);
}

Status verifyGdalRaster(const StagedFile& staged, int width, int height, int bands) {
    GdalErrorCapture errors;
    GdalDatasetPtr ds(GDALOpenEx(staged.writePath().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY,
                                 nullptr, nullptr, nullptr));
    auto* h = static_cast<GDALDatasetH>(ds.get());
    if (!h)
        return Status::failure(
            staged.failureText("what was written does not open" + errors.detail()));
    if (GDALGetRasterXSize(h) != width || GDALGetRasterYSize(h) != height ||
        GDALGetRasterCount(h) != bands)
        return Status::failure(staged.failureText("what was written reads back as another raster"));
    std::vector<double> row(static_cast<std::size_t>(width));
    for (int b = 1; b <= bands; ++b)
        for (int y : {0, height - 1})
            if (GDALRasterIO(GDALGetRasterBand(h, b), GF_Read, 0, y, width, 1, row.data(), width, 1,
                             GDT_Float64, 0, 0) != CE_None)
                return Status::failure(
                    staged.failureText("what was written does not read back" + errors.detail()));
    return success();
}

}  // namespace terracast::io::detail
