#include <terracast/io/GeoTiffWriter.h>

#include "IoSupport.h"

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
    return checkWritableTarget(path);
}

RgbaGeoTiffWriter::RgbaGeoTiffWriter(RgbaGeoTiffWriter&& o) noexcept
    : _path(std::move(o._path)),
      _width(o._width),
      _height(o._height),
      _staged(std::move(o._staged)),
      _dataset(std::move(o._dataset)) {
    o._staged.reset();
}

RgbaGeoTiffWriter::~RgbaGeoTiffWriter() {
    _dataset.reset();  // then _staged removes the private directory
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
    w._width = width;
    w._height = height;
    // GDAL writes by path: into a private directory of ours, never through a name
    // someone else could have planted.
    auto staged = StagedFile::create(path, StagedFile::Kind::PrivateDirectory, "the GeoTIFF");
    if (!staged) return R::failure(staged.error());
    w._staged.emplace(std::move(staged).value());
    GDALDriverH driver = GDALGetDriverByName("GTiff");
    if (!driver) return R::failure(path.string() + ": GDAL has no GTiff driver");
    CPLStringList options;
    options.AddString("TILED=YES");
    options.AddString("COMPRESS=DEFLATE");
    options.AddString("PREDICTOR=2");
    options.AddString("PHOTOMETRIC=RGB");
    options.AddString("ALPHA=UNASSOCIATED");
    options.AddString("BIGTIFF=IF_SAFER");
    w._dataset.reset(GDALCreate(driver, w._staged->writePath().c_str(), width, height, 4, GDT_Byte,
                                options.List()));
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
    if (!ds) return Status::failure(_path.string() + ": cannot write the GeoTIFF: not open");
    if (GDALDatasetRasterIO(ds, GF_Write, 0, row0, _width, rows, const_cast<std::uint8_t*>(rgba),
                            _width, rows, GDT_Byte, 4, nullptr, 4, 4 * _width, 1) != CE_None)
        return Status::failure(_path.string() + ": cannot write the GeoTIFF" + errors.detail());
    return success();
}

Status RgbaGeoTiffWriter::commit() {
    GdalErrorCapture errors;
    auto* ds = static_cast<GDALDatasetH>(_dataset.release());
    if (!ds || !_staged) return Status::failure(_path.string() + ": cannot write the GeoTIFF");
    GDALFlushCache(ds);
    GDALClose(ds);
    if (!errors.lastError().empty())
        return Status::failure(_staged->failureText("GDAL: " + errors.lastError()));
    if (auto ok = _staged->finish(); !ok) return ok;
    if (auto ok = detail::verifyGdalRaster(*_staged, _width, _height, 4); !ok) return ok;
    return _staged->commit();
}

}  // namespace terracast::io
