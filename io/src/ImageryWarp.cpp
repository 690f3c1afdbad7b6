#include "ImageryWarp.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include <unistd.h>

#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal_utils.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/Mosaic.h>
#include <terracast/io/Progress.h>

#include "ImageryStretch.h"
#include "IoSupport.h"

namespace terracast::io::detail {

namespace {

class Args {
  public:
    Args& add(const std::string& a) {
        _list.AddString(a.c_str());
        return *this;
    }
    Args& add(double v) { return add(std::string(CPLSPrintf("%.17g", v))); }
    char** get() { return _list.List(); }

  private:
    CPLStringList _list;
};

std::string memName(const char* what) {
    static std::atomic<unsigned> counter{0};
    return "/vsimem/terracast/imagery-" + std::string(what) + "-" + std::to_string(::getpid()) +
           "-" + std::to_string(counter++) + ".vrt";
}

/// /vsimem/ files, unlinked on destruction (after the datasets that use them).
struct MemFiles {
    std::vector<std::string> names;
    ~MemFiles() {
        for (const auto& n : names) VSIUnlink(n.c_str());
    }
};

struct Box {
    double minX = std::numeric_limits<double>::infinity();
    double minY = std::numeric_limits<double>::infinity();
    double maxX = -std::numeric_limits<double>::infinity();
    double maxY = -std::numeric_limits<double>::infinity();
    void grow(double x, double y) {
        if (!std::isfinite(x) || !std::isfinite(y)) return;
        minX = std::min(minX, x);
        minY = std::min(minY, y);
        maxX = std::max(maxX, x);
        maxY = std::max(maxY, y);
    }
    bool empty() const { return !(minX < maxX && minY < maxY); }
    Box intersect(const Box& o) const {
        Box b;
        b.minX = std::max(minX, o.minX);
        b.minY = std::max(minY, o.minY);
        b.maxX = std::min(maxX, o.maxX);
        b.maxY = std::min(maxY, o.maxY);
        return b;
    }
};

/// Points along the edges and through the inside of an axis-aligned box, through
/// `transform` (null: identity), as the bounding box of what transforms.
Box transformBox(const Box& box, OGRCoordinateTransformation* transform) {
    constexpr int kSteps = 16;
    std::vector<double> xs, ys;
    for (int a = 0; a <= kSteps; ++a)
        for (int b = 0; b <= kSteps; ++b) {
            xs.push_back(box.minX + (box.maxX - box.minX) * a / kSteps);
            ys.push_back(box.minY + (box.maxY - box.minY) * b / kSteps);
        }
    std::vector<int> ok(xs.size(), 1);
    if (transform) {
        GdalErrorCapture quiet;
        transform->Transform(int(xs.size()), xs.data(), ys.data(), nullptr, ok.data());
    }
    Box out;
    for (std::size_t k = 0; k < xs.size(); ++k)
        if (ok[k]) out.grow(xs[k], ys[k]);
    return out;
}

}  // namespace

Result<SourcePlacement> placeSource(GDALDatasetH ds, const std::string& file,
                                    const DatasetInfo& info,
                                    const std::function<void(const std::string&)>& warn) {
    using R = Result<SourcePlacement>;
    OGRSpatialReference demSrs, srcSrs;
    demSrs.importFromWkt(info.crsWkt.c_str());
    demSrs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    std::string srcWkt;
    if (auto* s = OGRSpatialReference::FromHandle(GDALGetSpatialRef(ds))) srcWkt = toWkt(*s);
    if (srcWkt.empty()) {
        warn(file + " has no CRS: assuming the DEM's (" + crsLabel(info.crsWkt) + ")");
        srcWkt = info.crsWkt;
    }
    srcSrs.importFromWkt(srcWkt.c_str());
    srcSrs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    const char* const sameOptions[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES",
                                       "CRITERION=EQUIVALENT_EXCEPT_AXIS_ORDER_GEOGCRS", nullptr};
    bool sameCrs = srcSrs.IsSame(&demSrs, sameOptions) != 0;
    std::unique_ptr<OGRCoordinateTransformation> demToSrc, srcToDem;
    if (!sameCrs) {
        demToSrc.reset(OGRCreateCoordinateTransformation(&demSrs, &srcSrs));
        srcToDem.reset(OGRCreateCoordinateTransformation(&srcSrs, &demSrs));
        if (!demToSrc || !srcToDem)
            return R::failure(file + ": no transformation from its CRS (" + crsLabel(srcWkt) +
                              ") to the DEM's (" + crsLabel(info.crsWkt) + ")");
        // Two spellings of one CRS (e.g. a BOUNDCRS with +towgs84=0 and its EPSG code)
        // transform as the identity over the DEM: then copy pixels, do not resample.
        const auto& e = info.extentCrs;
        double xs[5] = {e[0], e[2], e[0], e[2], 0.5 * (e[0] + e[2])};
        double ys[5] = {e[1], e[1], e[3], e[3], 0.5 * (e[1] + e[3])};
        double tx[5], ty[5];
        std::copy(xs, xs + 5, tx);
        std::copy(ys, ys + 5, ty);
        int ok[5] = {0, 0, 0, 0, 0};
        bool identity = false;
        {
            GdalErrorCapture quiet;
            identity = demToSrc->Transform(5, tx, ty, nullptr, ok) != 0;
        }
        const double tolerance = 1e-6 * std::min(info.pixelSizeX, info.pixelSizeY);
        for (int k = 0; k < 5 && identity; ++k)
            identity = ok[k] && std::abs(tx[k] - xs[k]) <= tolerance &&
                       std::abs(ty[k] - ys[k]) <= tolerance;
        if (identity) {
            sameCrs = true;
            srcWkt = info.crsWkt;
            demToSrc.reset();
            srcToDem.reset();
        }
    }
    SourcePlacement p;
    p.srcWkt = srcWkt;
    p.sameCrs = sameCrs;
    p.demToSrc = std::move(demToSrc);
    p.srcToDem = std::move(srcToDem);
    return R(std::move(p));
}

Result<std::optional<TargetGrid>> planTargetGrid(
    GDALDatasetH ds, const std::string& file, const std::array<double, 6>& srcGt,
    const DatasetInfo& info, const SourcePlacement& placement,
    const std::function<void(const std::string&)>& warn) {
    using R = Result<std::optional<TargetGrid>>;
    GdalErrorCapture errors;
    const bool sameCrs = placement.sameCrs;
    const int srcW = GDALGetRasterXSize(ds), srcH = GDALGetRasterYSize(ds);
    // Which part of the source lies over the DEM: the DEM's extent in the source's
    // pixel space (the DEM is local, so its transform is well-behaved), clipped.
    Box demBox;
    demBox.minX = info.extentCrs[0];
    demBox.minY = info.extentCrs[1];
    demBox.maxX = info.extentCrs[2];
    demBox.maxY = info.extentCrs[3];
    const Box demInSrc = transformBox(demBox, placement.demToSrc.get());
    double inv[6];
    std::array<double, 6> gt = srcGt;  // GDAL's signature takes it non-const
    if (!GDALInvGeoTransform(gt.data(), inv))
        return R::failure(file + ": its geotransform is not invertible");
    Box window;  // source pixel space
    for (double x : {demInSrc.minX, demInSrc.maxX})
        for (double y : {demInSrc.minY, demInSrc.maxY})
            window.grow(inv[0] + inv[1] * x + inv[2] * y, inv[3] + inv[4] * x + inv[5] * y);
    Box full;
    full.minX = 0;
    full.minY = 0;
    full.maxX = srcW;
    full.maxY = srcH;
    if (window.empty() || window.intersect(full).empty()) return R(std::nullopt);
    // One source pixel more on every side where it has them: bilinear sampling at the
    // DEM's border needs the pixels beyond it (else coarse imagery fades out there).
    window.minX -= 1.0;
    window.minY -= 1.0;
    window.maxX += 1.0;
    window.maxY += 1.0;
    const Box clipped = window.intersect(full);

    // The source's footprint over the DEM, in the DEM's CRS.
    auto srcPixelToCrs = [&](double c, double r) {
        return glm::dvec2(srcGt[0] + srcGt[1] * c + srcGt[2] * r,
                          srcGt[3] + srcGt[4] * c + srcGt[5] * r);
    };
    Box clippedSrcCrs;
    for (double c : {clipped.minX, clipped.maxX})
        for (double r : {clipped.minY, clipped.maxY}) {
            const glm::dvec2 p = srcPixelToCrs(c, r);
            clippedSrcCrs.grow(p.x, p.y);
        }
    const Box footprint = transformBox(clippedSrcCrs, placement.srcToDem.get());

    // The source's own resolution in the DEM's CRS, at the middle of the window.
    TargetGrid grid;
    double resX = 0, resY = 0;
    const bool northUp = srcGt[2] == 0.0 && srcGt[4] == 0.0;
    if (sameCrs && northUp) {
        resX = std::abs(srcGt[1]);
        resY = std::abs(srcGt[5]);
    } else {
        const double c = 0.5 * (clipped.minX + clipped.maxX),
                     r = 0.5 * (clipped.minY + clipped.maxY);
        double xs[3], ys[3];
        for (int k = 0; k < 3; ++k) {
            const glm::dvec2 p = srcPixelToCrs(c + (k == 1), r + (k == 2));
            xs[k] = p.x;
            ys[k] = p.y;
        }
        int ok[3] = {1, 1, 1};
        if (placement.srcToDem) placement.srcToDem->Transform(3, xs, ys, nullptr, ok);
        if (!(ok[0] && ok[1] && ok[2]))
            return R::failure(file + ": cannot transform it to the DEM's CRS (" +
                              crsLabel(info.crsWkt) + ")" + errors.detail());
        resX = std::hypot(xs[1] - xs[0], ys[1] - ys[0]);
        resY = std::hypot(xs[2] - xs[0], ys[2] - ys[0]);
        // Square pixels of the same area: the warp neither stretches nor squeezes.
        const double res = std::sqrt(resX * resY);
        resX = resY = res;
    }
    if (!(resX > 0.0 && resY > 0.0 && std::isfinite(resX) && std::isfinite(resY)))
        return R::failure(file + ": cannot find its resolution in the DEM's CRS");
    grid.ownResolution = std::sqrt(resX * resY);

    // Over the DEM's extent plus a margin of one image pixel, within the source's
    // footprint.
    Box wanted = demBox;
    wanted.minX -= resX;
    wanted.maxX += resX;
    wanted.minY -= resY;
    wanted.maxY += resY;
    Box target = wanted.intersect(footprint);
    if (target.empty()) return R(std::nullopt);
    // Snap outwards onto a pixel grid: the source's own when the CRS is the same (the
    // warp is then an exact copy of its pixels), else one anchored at the DEM's corner.
    const double anchorX = sameCrs && northUp ? srcGt[0] : demBox.minX;
    const double anchorY = sameCrs && northUp ? srcGt[3] : demBox.maxY;
    auto snap = [&](double res) {
        const double x0 = anchorX + std::floor((target.minX - anchorX) / res + 1e-9) * res;
        const double x1 = anchorX + std::ceil((target.maxX - anchorX) / res - 1e-9) * res;
        const double y1 = anchorY - std::floor((anchorY - target.maxY) / res + 1e-9) * res;
        const double y0 = anchorY - std::ceil((anchorY - target.minY) / res - 1e-9) * res;
        return std::array<double, 4>{x0, y0, x1, y1};
    };
    std::array<double, 4> e{};
    const double aspectY = resY / resX;
    double scale = 1.0;
    for (;;) {
        const double rx = resX * scale;
        e = snap(rx);
        if (aspectY != 1.0) {  // snap y with its own resolution
            const double ry = resY * scale;
            e[3] = anchorY - std::floor((anchorY - target.maxY) / ry + 1e-9) * ry;
            e[1] = anchorY - std::ceil((anchorY - target.minY) / ry - 1e-9) * ry;
        }
        const double w = std::round((e[2] - e[0]) / rx),
                     h = std::round((e[3] - e[1]) / (resY * scale));
        if (w <= kMaxImagerySide && h <= kMaxImagerySide && w * h <= kMaxImageryPixels) {
            grid.width = std::max(1, int(w));
            grid.height = std::max(1, int(h));
            break;
        }
        scale *= 1.25;
        grid.downsampled = true;
    }
    grid.gt = {e[0], resX * scale, 0.0, e[3], 0.0, -resY * scale};
    grid.extent = e;
    // Cubic keeps the image's own detail through the warp, so that sampling it bilinearly
    // afterwards comes closest to sampling the source bilinearly (on Landsat in EPSG:4326
    // over a UTM DEM: mean 0.66 levels off, against 0.90 for a bilinear warp).
    grid.resampling = grid.downsampled ? "average" : (sameCrs && northUp ? "near" : "cubic");
    if (grid.downsampled)
        warn(file + ": warped at " + CPLSPrintf("%.6g", resX * scale) + " instead of its own " +
             CPLSPrintf("%.6g", resX) + " CRS units per pixel (at most " +
             std::to_string(kMaxImagerySide) + " pixels a side over the DEM)");
    return R(std::optional<TargetGrid>(std::move(grid)));
}

std::string describeWarp(const TargetGrid& grid) {
    const std::string size = std::to_string(grid.width) + "x" + std::to_string(grid.height);
    if (grid.resampling == "near")
        return "copied to " + size + " (same CRS: its own pixels, no resampling)";
    if (grid.resampling == "average")
        return "average to " + size + " (coarser than its own pixels)";
    return grid.resampling + " to " + size;
}

Status warpToRgba(GDALDatasetH ds, const std::string& file, const SourcePlan& plan,
                  const std::string& demWkt, const ImageryLoadOptions& options, std::uint8_t* rgba,
                  std::uint64_t& covered, std::string& description,
                  const std::function<Status()>& intact) {
    GdalErrorCapture errors;
    // Select (or expand) the bands: a VRT the warper reads.
    MemFiles mem;
    Args select;
    select.add("-of").add("VRT");
    for (int b : plan.bands.bands) select.add("-b").add(std::to_string(b));
    if (plan.expand) select.add("-expand").add("rgba");
    if (!plan.expand && plan.bands.alpha)
        select.add("-colorinterp_" + std::to_string(plan.bands.bands.size())).add("alpha");
    GDALTranslateOptions* tOptions = GDALTranslateOptionsNew(select.get(), nullptr);
    int usageError = 0;
    mem.names.push_back(memName("select"));
    GdalDatasetPtr selected(GDALTranslate(mem.names.back().c_str(), ds, tOptions, &usageError));
    GDALTranslateOptionsFree(tOptions);
    if (!selected) return Status::failure(file + ": cannot read its bands" + errors.detail());
    GDALFlushCache(static_cast<GDALDatasetH>(selected.get()));
    auto* selectedDs = static_cast<GDALDatasetH>(selected.get());
    // Percentiles of the selected bands: a plain read, no .aux.xml beside the source.
    std::vector<Stretch> stretches(3);
    for (int k = 0; k < plan.colourBands && !plan.expand; ++k) {
        GDALRasterBandH band = GDALGetRasterBand(selectedDs, k + 1);
        if (GDALGetRasterDataType(band) == GDT_Byte) continue;
        stretches[std::size_t(k)] =
            percentileStretch(band, options.stretchLowPercent, options.stretchHighPercent);
        description += CPLSPrintf("; band %d: %g..%g", plan.bands.bands[std::size_t(k)],
                                  stretches[std::size_t(k)].lo, stretches[std::size_t(k)].hi);
    }
    const bool srcAlpha = plan.expand || plan.bands.alpha;

    Args warpArgs;
    warpArgs.add("-of").add("VRT").add("-t_srs").add(demWkt).add("-s_srs").add(plan.srcWkt);
    warpArgs.add("-te")
        .add(plan.grid.extent[0])
        .add(plan.grid.extent[1])
        .add(plan.grid.extent[2])
        .add(plan.grid.extent[3]);
    warpArgs.add("-ts").add(std::to_string(plan.grid.width)).add(std::to_string(plan.grid.height));
    warpArgs.add("-r").add(plan.grid.resampling).add("-et").add("0.02");
    if (srcAlpha) warpArgs.add("-srcalpha");
    warpArgs.add("-dstalpha").add("-wo").add("DST_ALPHA_MAX=255");
    warpArgs.add("-wo").add("NUM_THREADS=ALL_CPUS");
    if (srcAlpha) {
        const GDALDataType at =
            GDALGetRasterDataType(GDALGetRasterBand(selectedDs, GDALGetRasterCount(selectedDs)));
        if (at == GDT_UInt16 || at == GDT_Int16) warpArgs.add("-wo").add("SRC_ALPHA_MAX=65535");
    }
    GDALWarpAppOptions* wOptions = GDALWarpAppOptionsNew(warpArgs.get(), nullptr);
    if (!wOptions) return Status::failure(file + ": cannot warp it" + errors.detail());
    mem.names.push_back(memName("warped"));
    GdalDatasetPtr warped(
        GDALWarp(mem.names.back().c_str(), nullptr, 1, &selectedDs, wOptions, &usageError));
    GDALWarpAppOptionsFree(wOptions);
    if (!warped)
        return Status::failure(file + ": cannot warp it to the DEM's CRS (" + crsLabel(demWkt) +
                               ")" + errors.detail());
    auto* wds = static_cast<GDALDatasetH>(warped.get());
    const int outBands = GDALGetRasterCount(wds);  // colour bands + alpha
    const int inColour = outBands - 1;

    constexpr int kStrip = 128;  // the warped VRT's block height: each block warped once
    std::vector<float> buf(std::size_t(plan.grid.width) * kStrip * std::size_t(outBands));
    covered = 0;
    Progress progress("terracast: warping " + file, options.showProgress);
    for (int row0 = 0; row0 < plan.grid.height; row0 += kStrip) {
        const int rows = std::min(kStrip, plan.grid.height - row0);
        const int pixelSpace = int(sizeof(float)) * outBands;
        if (GDALDatasetRasterIO(wds, GF_Read, 0, row0, plan.grid.width, rows, buf.data(),
                                plan.grid.width, rows, GDT_Float32, outBands, nullptr, pixelSpace,
                                pixelSpace * plan.grid.width, int(sizeof(float))) != CE_None)
            return Status::failure(file + ": reading it failed" +
                                   (errors.lastError().empty()
                                        ? std::string(" (file truncated or corrupt?)")
                                        : errors.detail()));
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < plan.grid.width; ++c) {
                const float* v =
                    buf.data() + (std::size_t(r) * std::size_t(plan.grid.width) + std::size_t(c)) *
                                     std::size_t(outBands);
                std::uint8_t* out =
                    rgba +
                    4 * (std::size_t(row0 + r) * std::size_t(plan.grid.width) + std::size_t(c));
                const std::uint8_t a = toByte(double(v[outBands - 1]));
                out[3] = a;
                if (a == 0) {
                    out[0] = out[1] = out[2] = 0;
                    continue;
                }
                ++covered;
                for (int k = 0; k < 3; ++k) {
                    const int b = inColour >= 3 ? k : 0;
                    out[k] = stretches[std::size_t(b)].level(double(v[b]));
                }
            }
        if (auto ok = intact(); !ok) return ok;
        progress.update(double(row0 + rows) / double(plan.grid.height));
    }
    return success();
}

}  // namespace terracast::io::detail
