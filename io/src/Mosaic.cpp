#include <terracast/io/Mosaic.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/GdalGeoReference.h>
#include <terracast/io/InputFile.h>
#include <terracast/io/InputPaths.h>
#include <terracast/io/Limits.h>
#include "IoSupport.h"

namespace terracast::io {

void GdalDatasetCloser::operator()(void* dataset) const {
    if (dataset) GDALClose(static_cast<GDALDatasetH>(dataset));
}

Mosaic::~Mosaic() { dataset.reset(); }

Mosaic::MemFiles::~MemFiles() {
    for (const auto& name : names) VSIUnlink(name.c_str());
}

namespace {

using detail::endsWithNoCase;
using detail::toWkt;

/// A CPLStringList of options, for the gdal_utils option constructors.
class Args {
  public:
    Args& add(const std::string& a) {
        _list.AddString(a.c_str());
        return *this;
    }
    Args& add(double v) { return add(CPLSPrintf("%.17g", v)); }
    char** get() { return _list.List(); }

  private:
    CPLStringList _list;
};

struct Source {
    std::string file;
    GdalDatasetPtr dataset;
    std::array<double, 6> gt{0, 1, 0, 0, 0, -1};
    bool hasGeoTransform = false;
    std::string wkt;
    std::optional<double> nodata;
    GDALDataType type = GDT_Unknown;
    std::string unit;
};

/// Whether a header's size claim fits the file behind it, before anything reads a
/// sample: a text grid (.asc) needs at least two bytes per sample, an uncompressed
/// raw or GeoTIFF file its samples' bytes. A 60-byte .asc declaring 65536 x 65536
/// fails here, not after allocating 16 GiB. Compressed files cannot be bounded this
/// way; their reads fail when the data run out. (XYZ files may leave cells out, so
/// they are not bounded either.)
Status checkDeclaredSize(GDALDatasetH ds, const std::string& file) {
    if (file.rfind("/vsi", 0) == 0) return success();
    std::error_code ec;
    const auto fileBytes = std::filesystem::file_size(file, ec);
    if (ec) return success();
    const std::string driver = GDALGetDriverShortName(GDALGetDatasetDriver(ds));
    const std::uint64_t samples =
        std::uint64_t(GDALGetRasterXSize(ds)) * std::uint64_t(GDALGetRasterYSize(ds));
    const std::uint64_t sampleBytes =
        std::uint64_t(GDALGetDataTypeSizeBytes(GDALGetRasterDataType(GDALGetRasterBand(ds, 1))));
    static const char* const kText[] = {"AAIGrid", "GRASSASCIIGrid", "GSAG", "ISG"};
    static const char* const kRaw[] = {"EHdr",    "ENVI", "GenBin", "ISIS2",  "ISIS3",
                                       "PDS",     "BT",   "ERS",    "MFF",    "LAN",
                                       "SRTMHGT", "DTED", "GSBG",   "RRASTER"};
    std::uint64_t least = 0;
    for (const char* d : kText)
        if (driver == d) least = 2 * samples - 1;
    for (const char* d : kRaw)
        if (driver == d) least = samples * sampleBytes;
    if (driver == "GTiff" && !GDALGetMetadataItem(ds, "COMPRESSION", "IMAGE_STRUCTURE"))
        least = samples * sampleBytes;
    if (least <= fileBytes) return success();
    return Status::failure(file + ": its header declares " +
                           std::to_string(GDALGetRasterXSize(ds)) + "x" +
                           std::to_string(GDALGetRasterYSize(ds)) + " samples (at least " +
                           std::to_string(least) + " bytes) but the file holds " +
                           std::to_string(fileBytes) + " bytes (truncated or corrupt)");
}

Result<Source> openSource(const std::string& file) {
    using R = Result<Source>;
    std::error_code ec;
    VSIStatBufL vst{};
    const bool isVirtual = isGdalVirtualPath(file);  // /vsizip/, /vsicurl/, /vsimem/, ...
    if (isVirtual ? VSIStatL(file.c_str(), &vst) != 0 : !std::filesystem::exists(file, ec))
        return R::failure(file + ": no such file");
    if (isVirtual ? VSI_ISDIR(vst.st_mode) : std::filesystem::is_directory(file, ec))
        return R::failure(file + ": is a directory; pass the DEM files it holds");
    GdalErrorCapture errors;
    Source s;
    s.file = file;
    const std::string path = gdalPathFor(file);
    s.dataset.reset(GDALOpenEx(path.c_str(),
                               GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr,
                               nullptr, nullptr));
    auto* ds = static_cast<GDALDatasetH>(s.dataset.get());
    if (!ds) return R::failure(file + ": not a raster GDAL can read" + errors.detail());
    if (GDALGetRasterCount(ds) < 1) return R::failure(file + ": has no raster band");
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    s.type = GDALGetRasterDataType(band);
    if (GDALDataTypeIsComplex(s.type))
        return R::failure(file + ": band 1 holds complex numbers, not heights");
    s.hasGeoTransform = GDALGetGeoTransform(ds, s.gt.data()) == CE_None;
    if (!s.hasGeoTransform) s.gt = {0, 1, 0, 0, 0, -1};
    if (auto* srs = OGRSpatialReference::FromHandle(GDALGetSpatialRef(ds))) s.wkt = toWkt(*srs);
    int hasNodata = 0;
    const double nodata = GDALGetRasterNoDataValue(band, &hasNodata);
    if (hasNodata) s.nodata = nodata;
    // Past the limits already (a header may claim anything): say so before any
    // other check of its size.
    const std::int64_t width = GDALGetRasterXSize(ds), height = GDALGetRasterYSize(ds);
    if (width > kMaxGridSide || height > kMaxGridSide ||
        std::uint64_t(width) * std::uint64_t(height) > kMaxGridSamples)
        return R::failure(checkGridSize(file, width, height).error());
    if (path.rfind("/vsi", 0) != 0)  // an archive member: its size is not the file's
        if (auto ok = checkDeclaredSize(ds, file); !ok) return R::failure(ok.error());
    if (const char* unit = GDALGetRasterUnitType(band); unit && *unit) s.unit = unit;
    return R(std::move(s));
}

/// A Float32 single-band VRT of band 1 of `ds` with undefined colour interpretation,
/// so that GDALBuildVRT accepts sources of mixed types and colour interpretations.
Result<GdalDatasetPtr> normalized(GDALDatasetH ds, const std::string& file,
                                  const std::string& memName) {
    using R = Result<GdalDatasetPtr>;
    GdalErrorCapture errors;
    Args args;
    args.add("-of").add("VRT").add("-b").add("1").add("-ot").add("Float32");
    args.add("-colorinterp").add("undefined");
    GDALTranslateOptions* options = GDALTranslateOptionsNew(args.get(), nullptr);
    int usageError = 0;
    GdalDatasetPtr out(GDALTranslate(memName.c_str(), ds, options, &usageError));
    GDALTranslateOptionsFree(options);
    if (!out) return R::failure(file + ": cannot add it to the mosaic" + errors.detail());
    GDALFlushCache(static_cast<GDALDatasetH>(out.get()));
    return R(std::move(out));
}

/// Warps `src` to `reference`'s CRS on a grid aligned with the reference's pixels.
Result<GdalDatasetPtr> warpTo(GDALDatasetH in, const Source& src, const Source& reference,
                              const std::string& memName) {
    using R = Result<GdalDatasetPtr>;
    GdalErrorCapture errors;
    const double resX = std::abs(reference.gt[1]), resY = std::abs(reference.gt[5]);
    auto warp = [&](Args& args, const std::string& dest) -> GdalDatasetPtr {
        GDALWarpAppOptions* options = GDALWarpAppOptionsNew(args.get(), nullptr);
        if (!options) return nullptr;
        int usageError = 0;
        GDALDatasetH out = GDALWarp(dest.c_str(), nullptr, 1, &in, options, &usageError);
        GDALWarpAppOptionsFree(options);
        return GdalDatasetPtr(out);
    };
    Args common;
    common.add("-of").add("VRT").add("-t_srs").add(reference.wkt).add("-r").add("bilinear");
    common.add("-ot").add("Float32").add("-dstnodata").add("nan");
    Args first = common;
    first.add("-tr").add(resX).add(resY);
    GdalDatasetPtr probe = warp(first, "");
    if (!probe)
        return R::failure(src.file + ": cannot warp it to the mosaic's CRS" + errors.detail());
    std::array<double, 6> gt{};
    GDALGetGeoTransform(static_cast<GDALDatasetH>(probe.get()), gt.data());
    const double w = GDALGetRasterXSize(static_cast<GDALDatasetH>(probe.get()));
    const double h = GDALGetRasterYSize(static_cast<GDALDatasetH>(probe.get()));
    // Snap the suggested extent outwards onto the reference's pixel grid.
    const double x0 = reference.gt[0], y0 = reference.gt[3];
    const double minX = x0 + std::floor((gt[0] - x0) / resX + 1e-6) * resX;
    const double maxX = x0 + std::ceil((gt[0] + w * gt[1] - x0) / resX - 1e-6) * resX;
    const double maxY = y0 - std::floor((y0 - gt[3]) / resY + 1e-6) * resY;
    const double minY = y0 - std::ceil((y0 - (gt[3] + h * gt[5])) / resY - 1e-6) * resY;
    Args aligned = common;
    aligned.add("-te").add(minX).add(minY).add(maxX).add(maxY).add("-tr").add(resX).add(resY);
    GdalDatasetPtr out = warp(aligned, memName);
    if (!out)
        return R::failure(src.file + ": cannot warp it to the mosaic's CRS" + errors.detail());
    GDALFlushCache(static_cast<GDALDatasetH>(out.get()));  // writes the VRT the mosaic reopens
    return R(std::move(out));
}

/// A part's extent in the mosaic's CRS (pixel edges): minX, minY, maxX, maxY.
using Extent = std::array<double, 4>;

Extent extentOf(GDALDatasetH ds) {
    std::array<double, 6> gt{};
    GDALGetGeoTransform(ds, gt.data());
    const double x1 = gt[0] + gt[1] * GDALGetRasterXSize(ds);
    const double y1 = gt[3] + gt[5] * GDALGetRasterYSize(ds);
    return {std::min(gt[0], x1), std::min(gt[3], y1), std::max(gt[0], x1), std::max(gt[3], y1)};
}

/// The fraction of the mosaic's samples inside some part's extent, counted on a
/// grid of at most kCells x kCells blocks of samples where a block a part touches
/// counts as covered: never less than the true fraction, so rounding can only let
/// a mosaic through, never refuse one.
double coveredFraction(const Mosaic& m, const std::vector<Extent>& parts) {
    constexpr int kCells = 1024;
    const int cols = std::min(m.width, kCells), rows = std::min(m.height, kCells);
    const double cellW = double(m.width) / cols, cellH = double(m.height) / rows;
    std::vector<unsigned char> covered(std::size_t(cols) * std::size_t(rows), 0);
    const auto& gt = m.geoTransform;  // north-up: every part is
    for (const Extent& e : parts) {
        const double px0 = (e[0] - gt[0]) / gt[1], px1 = (e[2] - gt[0]) / gt[1];
        const double py0 = (e[3] - gt[3]) / gt[5], py1 = (e[1] - gt[3]) / gt[5];
        // Clamped as doubles first: a part is inside the mosaic, but no cast may overflow.
        auto block = [](double at, int blocks) { return int(std::clamp(at, 0.0, double(blocks))); };
        const int i0 = block(std::floor(std::min(px0, px1) / cellW), cols);
        const int i1 = block(std::ceil(std::max(px0, px1) / cellW), cols);
        const int j0 = block(std::floor(std::min(py0, py1) / cellH), rows);
        const int j1 = block(std::ceil(std::max(py0, py1) / cellH), rows);
        for (int j = j0; j < j1; ++j)
            std::fill_n(covered.begin() + std::ptrdiff_t(j) * cols + i0, i1 - i0, 1);
    }
    return double(std::count(covered.begin(), covered.end(), 1)) / double(covered.size());
}

/// "FILE: lon A..B, lat C..D; ..." for the first few parts (CRS units without a CRS).
std::string describeExtents(const std::vector<std::string>& files, const std::vector<Extent>& parts,
                            const std::string& crsWkt) {
    constexpr std::size_t kListed = 8;
    std::unique_ptr<OGRCoordinateTransformation> toLonLat;
    if (!crsWkt.empty()) {
        OGRSpatialReference crs, wgs84;
        crs.importFromWkt(crsWkt.c_str());
        wgs84.SetWellKnownGeogCS("WGS84");
        wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        crs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        toLonLat.reset(OGRCreateCoordinateTransformation(&crs, &wgs84));
    }
    std::string text;
    for (std::size_t k = 0; k < parts.size() && k < kListed; ++k) {
        Extent e = parts[k];
        const bool lonLat = toLonLat && toLonLat->TransformBounds(e[0], e[1], e[2], e[3], &e[0],
                                                                  &e[1], &e[2], &e[3], 21);
        text +=
            (k ? "; " : "") + files[k] +
            CPLSPrintf(lonLat ? ": lon %.4f..%.4f, lat %.4f..%.4f" : ": x %.9g..%.9g, y %.9g..%.9g",
                       e[0], e[2], e[1], e[3]);
    }
    if (parts.size() > kListed)
        text += "; and " + std::to_string(parts.size() - kListed) + " more files";
    return text;
}

/// The far-apart check (Mosaic.h): a note under kSparseMosaicWarnCoverage, an
/// error under kSparseMosaicErrorCoverage unless `allowSparse`.
Status checkCoverage(Mosaic& m, const std::vector<std::string>& files,
                     const std::vector<Extent>& parts, bool allowSparse) {
    const double covered = coveredFraction(m, parts);
    if (covered >= kSparseMosaicWarnCoverage) return success();
    const std::string what =
        m.name +
        CPLSPrintf(
            ": the files cover only %.1f %% of the mosaic's extent, so %.1f %% of its %d x "
            "%d samples ",
            100 * covered, 100 * (1 - covered), m.width, m.height);
    const std::string extents = describeExtents(files, parts, m.crsWkt);
    if (covered < kSparseMosaicErrorCoverage && !allowSparse)
        return Status::failure(
            what + "would be empty (the limit is " +
            CPLSPrintf("%.0f %%", 100 * (1 - kSparseMosaicErrorCoverage)) + "): " + extents +
            ". Files this far apart are separate datasets: run terracast once per group of "
            "neighbouring files (or pass --allow-sparse-mosaic to build it anyway)");
    m.notes.push_back(what + "are empty: " + extents);
    return success();
}

}  // namespace

std::string gdalPathFor(const std::string& file) {
    if (!endsWithNoCase(file, ".zip")) return file;
    std::error_code ec;
    const std::string archive =
        file.rfind("/vsizip/", 0) == 0
            ? file
            : "/vsizip/" +
                  (isGdalVirtualPath(file) ? file : std::filesystem::absolute(file, ec).string());
    char** entries = VSIReadDirRecursive(archive.c_str());
    std::string member, firstFile;
    for (int k = 0; entries && entries[k]; ++k) {
        const std::string e = entries[k];
        if (e.empty() || e.back() == '/') continue;
        if (firstFile.empty()) firstFile = e;
        if (member.empty() && hasRasterExtension(e)) member = e;
    }
    CSLDestroy(entries);
    if (member.empty()) member = firstFile;
    return member.empty() ? archive : archive + "/" + member;
}

std::string crsLabel(const std::string& crsWkt) {
    const CrsDescription d = describeCrs(crsWkt);
    if (d.epsg) return "EPSG:" + std::to_string(*d.epsg);
    if (!d.name.empty()) return "\"" + d.name + "\"";
    return "an unknown CRS";
}

Result<Mosaic> openMosaic(const std::vector<std::string>& files, const MosaicOptions& options) {
    using R = Result<Mosaic>;
    ensureGdalRegistered();
    if (files.empty()) return R::failure("no DEM files given");
    auto first = openSource(files.front());
    if (!first) return R::failure(first.error());
    Source ref = std::move(first).value();
    Mosaic m;
    m.name = files.size() == 1
                 ? ref.file
                 : ref.file + " (mosaic of " + std::to_string(files.size()) + " files)";
    m.crsWkt = ref.wkt;
    m.declaredNodata = ref.nodata;
    if (!ref.unit.empty()) m.heightUnit = ref.unit;

    std::vector<Extent> extents;  // of each part of a mosaic, in its CRS
    if (files.size() == 1) {
        m.dataset = std::move(ref.dataset);
    } else {
        GdalErrorCapture errors;
        OGRSpatialReference refSrs;
        if (!ref.wkt.empty()) refSrs.importFromWkt(ref.wkt.c_str());
        auto memName = [&m](const char* what) {
            static std::atomic<unsigned> counter{0};
            m.memFiles.names.push_back("/vsimem/terracast/" + std::string(what) + "-" +
                                       std::to_string(counter++) + ".vrt");
            return m.memFiles.names.back();
        };
        // One source at a time: opened, described, turned into a /vsimem/ VRT that
        // names it, and closed again before the next one is opened.
        std::vector<std::string> parts;
        for (std::size_t k = 0; k < files.size(); ++k) {
            std::optional<Source> opened;
            if (k > 0) {
                auto s = openSource(files[k]);
                if (!s) return R::failure(s.error());
                opened.emplace(std::move(s).value());
            }
            Source& s = k == 0 ? ref : *opened;
            if (!s.hasGeoTransform)
                return R::failure(s.file + ": has no geotransform, so it cannot join a mosaic");
            if (s.wkt.empty() != ref.wkt.empty())
                return R::failure(
                    s.file + (s.wkt.empty() ? ": has no CRS but " : ": has a CRS but ") + ref.file +
                    (s.wkt.empty() ? " has one" : " has none") + "; cannot mosaic them");
            if (s.gt[2] != 0 || s.gt[4] != 0)
                return R::failure(s.file + ": its grid is rotated; mosaics need north-up grids");
            OGRSpatialReference srs;
            if (!s.wkt.empty()) srs.importFromWkt(s.wkt.c_str());
            GdalDatasetPtr warped;
            if (k > 0 && !s.wkt.empty() && !srs.IsSame(&refSrs)) {
                auto w =
                    warpTo(static_cast<GDALDatasetH>(s.dataset.get()), s, ref, memName("warped"));
                if (!w) return R::failure(w.error());
                m.notes.push_back(s.file + " is in " + crsLabel(s.wkt) + ", warped to " +
                                  crsLabel(ref.wkt));
                warped = std::move(w).value();
            }
            auto part =
                normalized(static_cast<GDALDatasetH>(warped ? warped.get() : s.dataset.get()),
                           s.file, memName("source"));
            if (!part) return R::failure(part.error());
            parts.push_back(m.memFiles.names.back());
            extents.push_back(extentOf(static_cast<GDALDatasetH>(part.value().get())));
            // Closing writes the VRTs to /vsimem/ and releases the source.
            part.value().reset();
            warped.reset();
            s.dataset.reset();
        }
        std::vector<const char*> names;
        for (const auto& p : parts) names.push_back(p.c_str());
        Args args;
        args.add("-b").add("1").add("-resolution").add("user");
        args.add("-tr").add(std::abs(ref.gt[1])).add(std::abs(ref.gt[5]));
        args.add("-vrtnodata").add("nan");  // where no source has a valid sample
        GDALBuildVRTOptions* vrtOptions = GDALBuildVRTOptionsNew(args.get(), nullptr);
        int usageError = 0;
        m.dataset.reset(
            GDALBuildVRT("", int(names.size()), nullptr, names.data(), vrtOptions, &usageError));
        GDALBuildVRTOptionsFree(vrtOptions);
        if (!m.dataset) return R::failure(m.name + ": cannot build the mosaic" + errors.detail());
    }

    auto* ds = static_cast<GDALDatasetH>(m.dataset.get());
    m.width = GDALGetRasterXSize(ds);
    m.height = GDALGetRasterYSize(ds);
    if (GDALGetGeoTransform(ds, m.geoTransform.data()) != CE_None)
        m.geoTransform = {0, 1, 0, 0, 0, -1};
    int hasNodata = 0;
    const double nodata = GDALGetRasterNoDataValue(GDALGetRasterBand(ds, 1), &hasNodata);
    if (hasNodata) m.nodata = nodata;
    if (!extents.empty())
        if (auto ok = checkCoverage(m, files, extents, options.allowSparse); !ok)
            return R::failure(ok.error());
    return R(std::move(m));
}

}  // namespace terracast::io
