#include <terracast/io/GeoTiffWriter.h>

#include "IoSupport.h"

#include <unistd.h>

#include <cpl_string.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <terracast/io/GdalError.h>

namespace terracast::io {

namespace fs = std::filesystem;

Status checkGeoTiffPath(const fs::path& path) {
    std::string ext = path.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".tif" && ext != ".tiff")
        return Status::failure(path.string() + ": an ortho map is a GeoTIFF; name it .tif");
    return detail::checkWritableFile(path);
}

RgbaGeoTiffWriter::RgbaGeoTiffWriter(RgbaGeoTiffWriter&& o) noexcept
    : _path(std::move(o._path)),
      _tmp(std::move(o._tmp)),
      _width(o._width),
      _dataset(std::move(o._dataset)) {
    o._tmp.clear();
}

RgbaGeoTiffWriter::~RgbaGeoTiffWriter() {
    if (_dataset) {
        _dataset.reset();
        std::error_code ec;
        fs::remove(_tmp, ec);
    }
}

Result<RgbaGeoTiffWriter> RgbaGeoTiffWriter::create(const fs::path& path, int width, int height,
                                                    const std::array<double, 6>& gt,
                                                    const std::string& crsWkt) {
    using R = Result<RgbaGeoTiffWriter>;
    ensureGdalRegistered();
    if (auto ok = checkGeoTiffPath(path); !ok) return R::failure(ok.error());
    GdalErrorCapture errors;
    RgbaGeoTiffWriter w;
    w._path = path;
    w._tmp = path;
    w._tmp.replace_extension();
    w._tmp += ".tmp." + std::to_string(::getpid()) + path.extension().string();
    w._width = width;
    GDALDriverH driver = GDALGetDriverByName("GTiff");
    if (!driver) return R::failure(path.string() + ": GDAL has no GTiff driver");
    CPLStringList options;
    options.AddString("TILED=YES");
    options.AddString("COMPRESS=DEFLATE");
    options.AddString("PREDICTOR=2");
    options.AddString("PHOTOMETRIC=RGB");
    options.AddString("ALPHA=UNASSOCIATED");
    options.AddString("BIGTIFF=IF_SAFER");
    w._dataset.reset(
        GDALCreate(driver, w._tmp.c_str(), width, height, 4, GDT_Byte, options.List()));
    auto* ds = static_cast<GDALDatasetH>(w._dataset.get());
    if (!ds) return R::failure(path.string() + ": cannot create the GeoTIFF" + errors.detail());
    GDALSetGeoTransform(ds, const_cast<double*>(gt.data()));
    if (!crsWkt.empty()) GDALSetProjection(ds, crsWkt.c_str());
    const GDALColorInterp interp[4] = {GCI_RedBand, GCI_GreenBand, GCI_BlueBand, GCI_AlphaBand};
    for (int b = 0; b < 4; ++b)
        GDALSetRasterColorInterpretation(GDALGetRasterBand(ds, b + 1), interp[b]);
    GDALSetMetadataItem(ds, "TIFFTAG_SOFTWARE", "terracast", nullptr);
    return R(std::move(w));
}

Status RgbaGeoTiffWriter::writeRows(int row0, int rows, const std::uint8_t* rgba) {
    GdalErrorCapture errors;
    auto* ds = static_cast<GDALDatasetH>(_dataset.get());
    if (GDALDatasetRasterIO(ds, GF_Write, 0, row0, _width, rows, const_cast<std::uint8_t*>(rgba),
                            _width, rows, GDT_Byte, 4, nullptr, 4, 4 * _width, 1) != CE_None)
        return Status::failure(_path.string() + ": cannot write the GeoTIFF" + errors.detail());
    return success();
}

Status RgbaGeoTiffWriter::commit() {
    GdalErrorCapture errors;
    auto* ds = static_cast<GDALDatasetH>(_dataset.release());
    GDALFlushCache(ds);
    GDALClose(ds);
    const bool flushed = CPLGetLastErrorType() < CE_Failure;
    std::error_code ec;
    if (!flushed || !errors.lastError().empty()) {
        fs::remove(_tmp, ec);
        return Status::failure(_path.string() + ": cannot write the GeoTIFF" + errors.detail());
    }
    return detail::moveIntoPlace(_tmp, _path, "the GeoTIFF");
}

}  // namespace terracast::io
