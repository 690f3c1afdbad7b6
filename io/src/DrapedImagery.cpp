// Imagery draped over a DEM: for each source, open it, choose its bands, place it
// over the DEM and plan the warped grid, then map its cache or warp it (into the
// cache's reserved temporary when one can be written, else into memory).
#include <terracast/io/DrapedImagery.h>

#include <cmath>
#include <filesystem>
#include <optional>

#include <cpl_string.h>
#include <gdal.h>

#include <terracast/core/Timing.h>
#include <terracast/io/GdalError.h>
#include <terracast/io/Mosaic.h>
#include <terracast/io/SourceFingerprint.h>

#include "ImageryBands.h"
#include "ImageryCache.h"
#include "ImageryWarp.h"

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

/// One RGBA8 image, mapped from a cache file or owned.
struct Pixels {
    std::vector<std::uint8_t> owned;
    MappedFile map;
    const std::uint8_t* data = nullptr;
};

}  // namespace

struct DrapedImagery::Impl {
    std::vector<std::unique_ptr<Pixels>> pixels;
    std::vector<ImageryLayer> layers;
    std::vector<ImagerySourceInfo> sources;
    double prepareSeconds = 0;
};

DrapedImagery::DrapedImagery() : _impl(std::make_unique<Impl>()) {}
DrapedImagery::DrapedImagery(DrapedImagery&&) noexcept = default;
DrapedImagery& DrapedImagery::operator=(DrapedImagery&&) noexcept = default;
DrapedImagery::~DrapedImagery() = default;
const std::vector<ImageryLayer>& DrapedImagery::layers() const { return _impl->layers; }
const std::vector<ImagerySourceInfo>& DrapedImagery::sources() const { return _impl->sources; }
double DrapedImagery::prepareSeconds() const { return _impl->prepareSeconds; }

ImageryLayer imageryLayerFor(int width, int height, const std::uint8_t* rgba,
                             const std::array<double, 6>& img, const std::array<double, 6>& dem,
                             const GridFrame& demFrame) {
    const glm::dmat2 aImg(glm::dvec2(img[1], img[4]), glm::dvec2(img[2], img[5]));
    const glm::dmat2 aDem(glm::dvec2(dem[1], dem[4]), glm::dvec2(dem[2], dem[5]));
    const glm::dmat2 demFromCrs = glm::inverse(aDem);
    const glm::dvec2 tImg(img[0], img[3]), tDem(dem[0], dem[3]);
    // Image sample (c, r) → CRS → DEM grid (sample (i, j) at (i, j)) → world.
    const glm::dmat2 xyFromSample = demFrame.xyFromGrid * demFromCrs * aImg;
    const glm::dvec2 demGridOfSample0 =
        demFromCrs * (aImg * glm::dvec2(0.5) + tImg - tDem) - glm::dvec2(0.5);
    const glm::dvec2 offset = demFrame.xyFromGrid * demGridOfSample0 + demFrame.xyOffset;
    return ImageryLayer(width, height, rgba, xyFromSample, offset);
}

namespace {

ImagerySourceInfo skippedSource(const std::string& file) {
    ImagerySourceInfo info;
    info.file = file;
    return info;
}

/// Loads one source into `impl` (or warns and skips it). Errors name the file.
Status loadOne(const std::string& file, const Dataset& dem, const ImageryLoadOptions& options,
               DrapedImagery::Impl& impl) {
    const auto warn = options.warn ? options.warn : [](const std::string&) {};
    GdalErrorCapture errors;
    // 1. Open the source: a georeferenced raster over a DEM with a CRS.
    auto fp = fingerprintSources({file});
    if (!fp) return Status::failure(fp.error());
    GdalDatasetPtr src(GDALOpenEx(gdalPathFor(file).c_str(),
                                  GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR,
                                  nullptr, nullptr, nullptr));
    auto* ds = static_cast<GDALDatasetH>(src.get());
    if (!ds) return Status::failure(file + ": not a raster GDAL can read" + errors.detail());
    std::array<double, 6> srcGt{};
    if (GDALGetGeoTransform(ds, srcGt.data()) != CE_None)
        return Status::failure(file +
                               ": has no georeferencing (no geotransform, world file or GCPs "
                               "GDAL can use); terracast cannot place it over the DEM");
    const DatasetInfo& info = dem.info();
    if (!info.hasCrs) {
        warn(file + ": the DEM has no CRS, so imagery cannot be placed on it; skipped");
        impl.sources.push_back(skippedSource(file));
        return success();
    }
    // 2. Its CRS against the DEM's, its bands, and the grid it is warped to.
    auto placement = detail::placeSource(ds, file, info, warn);
    if (!placement) return Status::failure(placement.error());
    auto bands = detail::chooseBands(ds, file, options.bands);
    if (!bands) return Status::failure(bands.error());
    if (!bands->note.empty()) warn(bands->note);
    auto skipNoOverlap = [&]() {
        const auto& e = info.extentLonLat;
        warn(file + " does not overlap the DEM (which covers " +
             CPLSPrintf("lon %.4f..%.4f, lat %.4f..%.4f", e[0], e[2], e[1], e[3]) +
             "): ignored, the tint shows instead");
        impl.sources.push_back(skippedSource(file));
        return success();
    };
    auto planned = detail::planTargetGrid(ds, file, srcGt, info, placement.value(), warn);
    if (!planned) return Status::failure(planned.error());
    if (!planned.value()) return skipNoOverlap();
    const detail::TargetGrid& grid = *planned.value();

    // 3. The description and the cache identity (the stretch follows from the source
    //    and the percentiles, both in it).
    const bool expand = bands->palette;
    const int colourBands = expand ? 3 : int(bands->bands.size()) - (bands->alpha ? 1 : 0);
    bool wide = false;
    for (int k = 0; k < colourBands && !expand; ++k)
        wide = wide || GDALGetRasterDataType(GDALGetRasterBand(ds, bands->bands[std::size_t(k)])) !=
                           GDT_Byte;
    std::string description =
        "bands " + detail::joinBands(bands->bands) + (expand ? " (palette)" : "");
    if (wide)
        description += CPLSPrintf(", stretched %g-%g %%", options.stretchLowPercent,
                                  options.stretchHighPercent);
    description += ", " + grid.resampling + " to " + std::to_string(grid.width) + "x" +
                   std::to_string(grid.height);
    detail::ImageryCacheKey key;
    key.fingerprint = fp->text;
    key.fingerprint +=
        "imagery v" + std::to_string(detail::kImageryFormatVersion) + "; " + description + "\n";
    key.fingerprint += "dem " + info.crsWkt + "\n";
    for (double g : grid.gt) key.fingerprint += CPLSPrintf("%.17g ", g);
    key.fingerprint += "\n";
    key.width = grid.width;
    key.height = grid.height;
    key.geoTransform = grid.gt;

    ImagerySourceInfo source;
    source.file = file;
    source.overlaps = true;
    source.width = grid.width;
    source.height = grid.height;
    source.geoTransform = grid.gt;
    source.description = description;

    // 4. The cache if it checks out; else the warp, into the cache being written or
    //    into memory.
    std::optional<fs::path> cachePath;
    if (options.useCache && !info.cachePath.empty())
        cachePath =
            detail::imageryCachePath(fp->canonicalPaths.front(), info.cachePath, options.bands,
                                     options.stretchLowPercent, options.stretchHighPercent);
    auto pixels = std::make_unique<Pixels>();
    std::optional<detail::MappedImagery> cached;
    if (cachePath) cached = detail::mapImageryCache(*cachePath, key);
    if (cached) {
        pixels->map = std::move(cached->mapping);
        pixels->data = cached->pixels;
        source.cachePath = cachePath->string();
        source.cacheHit = true;
    } else {
        detail::SourcePlan plan;
        plan.bands = bands.value();
        plan.expand = expand;
        plan.colourBands = colourBands;
        plan.srcWkt = placement->srcWkt;
        plan.grid = grid;
        // Warps into `out`; the description gets the stretch ranges of the warp that
        // is kept.
        std::uint64_t covered = 0;
        auto warpInto = [&](std::uint8_t* out, const std::function<Status()>& intact) {
            std::string warped = description;
            auto ok = detail::warpToRgba(ds, file, plan, info.crsWkt, options, out, covered, warped,
                                         intact);
            if (ok) source.description = warped;
            return ok;
        };
        auto cannotCache = [&](const std::string& why) {
            warn("cannot write imagery cache (" + why + "): keeping it in memory");
        };
        auto inMemory = [&]() {
            pixels->owned.assign(4ull * std::size_t(grid.width) * std::size_t(grid.height), 0);
            pixels->data = pixels->owned.data();
            return warpInto(pixels->owned.data(), [] { return success(); });
        };
        std::optional<detail::ImageryCacheWriter> writer;
        if (cachePath && options.cacheWritable) {
            auto created = detail::ImageryCacheWriter::create(*cachePath, key);
            if (created)
                writer.emplace(std::move(created).value());
            else
                cannotCache(created.error());
        }
        if (writer) {
            if (auto ok = warpInto(writer->pixels(), [&] { return writer->checkIntact(); }); !ok) {
                if (auto intact = writer->checkIntact(); intact) return ok;
                // The temporary was truncated or removed while it was filled.
                cannotCache(writer->checkIntact().error());
                writer.reset();
                if (auto again = inMemory(); !again) return again;
            } else if (covered == 0) {
                return skipNoOverlap();  // the writer's temporary goes with it
            } else {
                auto committed = std::move(*writer).commit();
                if (committed) {
                    pixels->data = writer->pixelsOf(committed->mapping);
                    pixels->map = std::move(committed->mapping);
                    if (committed->saved)
                        source.cachePath = cachePath->string();
                    else
                        cannotCache(committed->whyNotSaved);
                } else {
                    cannotCache(committed.error());
                    writer.reset();
                    if (auto again = inMemory(); !again) return again;
                }
            }
        } else if (auto ok = inMemory(); !ok) {
            return ok;
        }
        if (covered == 0) return skipNoOverlap();
    }
    impl.layers.push_back(imageryLayerFor(grid.width, grid.height, pixels->data, grid.gt,
                                          info.geoTransform, dem.gridFrame(1.0)));
    impl.pixels.push_back(std::move(pixels));
    impl.sources.push_back(std::move(source));
    return success();
}

}  // namespace

Result<DrapedImagery> DrapedImagery::load(const std::vector<std::string>& files, const Dataset& dem,
                                          const ImageryLoadOptions& options) {
    using R = Result<DrapedImagery>;
    const auto start = SteadyClock::now();
    ensureGdalRegistered();
    DrapedImagery imagery;
    for (const auto& file : files)
        if (auto ok = loadOne(file, dem, options, *imagery._impl); !ok)
            return R::failure(ok.error());
    imagery._impl->prepareSeconds = secondsSince(start);
    return R(std::move(imagery));
}

}  // namespace terracast::io
