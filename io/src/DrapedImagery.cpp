// Imagery draped over a DEM: for each source, open it (or compose its band files),
// choose its bands, place it over the DEM and plan the warped grid, then map its cache
// or warp it (into the cache's reserved temporary when one can be written, else into
// memory). Last, warn of sources that later ones hide completely.
#include <terracast/io/DrapedImagery.h>

#include <algorithm>
#include <array>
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

/// Where a layer came from, for the warning about hidden sources.
struct LayerOrigin {
    std::string file;
    std::array<double, 6> geoTransform{};  ///< the layer's grid, in the DEM's CRS
    /// A single-band file (not band files): its size, geotransform and CRS, else empty.
    std::string singleBandGrid;
};

}  // namespace

struct DrapedImagery::Impl {
    std::vector<std::unique_ptr<Pixels>> pixels;
    std::vector<ImageryLayer> layers;
    std::vector<LayerOrigin> origins;  ///< one per layer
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
Status loadOne(const ImagerySource& source, const Dataset& dem, const ImageryLoadOptions& options,
               DrapedImagery::Impl& impl) {
    const auto warn = options.warn ? options.warn : [](const std::string&) {};
    GdalErrorCapture errors;
    // 1. Open the source (compose its band files): a georeferenced raster over a DEM
    //    with a CRS.
    if (source.files.empty()) return Status::failure("imagery: a source without a file");
    const std::string file =
        source.bandFiles ? detail::bandFilesName(source.files) : source.files.front();
    auto fp = fingerprintSources(source.files);
    if (!fp) return Status::failure(fp.error());
    std::optional<detail::ComposedBands> composed;
    GdalDatasetPtr src;
    if (source.bandFiles) {
        auto c = detail::composeBandFiles(source.files);
        if (!c) return Status::failure(c.error());
        composed.emplace(std::move(c).value());
    } else {
        src.reset(GDALOpenEx(gdalPathFor(file).c_str(),
                             GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr,
                             nullptr, nullptr));
    }
    auto* ds = static_cast<GDALDatasetH>(composed ? composed->dataset.get() : src.get());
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
    // Band files are the bands, in order.
    const std::vector<int> requested =
        source.bandFiles
            ? (source.files.size() == 3 ? std::vector<int>{1, 2, 3} : std::vector<int>{1})
            : options.bands;
    auto bands = detail::chooseBands(ds, file, requested);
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
    std::string description = "bands " + detail::joinBands(bands->bands) +
                              (source.bandFiles ? " (one per file)" : "") +
                              (expand ? " (palette)" : "");
    if (wide)
        description += CPLSPrintf(", stretched %g-%g %%", options.stretchLowPercent,
                                  options.stretchHighPercent);
    description += ", " + detail::describeWarp(grid);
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

    ImagerySourceInfo loaded;
    loaded.file = file;
    loaded.overlaps = true;
    loaded.width = grid.width;
    loaded.height = grid.height;
    loaded.geoTransform = grid.gt;
    loaded.description = description;

    // 4. The cache if it checks out; else the warp, into the cache being written or
    //    into memory.
    std::optional<fs::path> cachePath;
    if (options.useCache && !info.cachePath.empty()) {
        std::string identity = source.bandFiles ? "band files" : "";
        for (const auto& path : fp->canonicalPaths)
            identity += (identity.empty() ? "" : "\n") + path;
        cachePath = detail::imageryCachePath(identity, info.cachePath, requested,
                                             options.stretchLowPercent, options.stretchHighPercent);
    }
    auto pixels = std::make_unique<Pixels>();
    std::optional<detail::MappedImagery> cached;
    if (cachePath) cached = detail::mapImageryCache(*cachePath, key);
    if (cached) {
        pixels->map = std::move(cached->mapping);
        pixels->data = cached->pixels;
        loaded.cachePath = cachePath->string();
        loaded.cacheHit = true;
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
            if (ok) loaded.description = warped;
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
                        loaded.cachePath = cachePath->string();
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
    LayerOrigin origin;
    origin.file = file;
    origin.geoTransform = grid.gt;
    if (!source.bandFiles && GDALGetRasterCount(ds) == 1) {
        origin.singleBandGrid =
            CPLSPrintf("%dx%d ", GDALGetRasterXSize(ds), GDALGetRasterYSize(ds));
        for (double g : srcGt) origin.singleBandGrid += CPLSPrintf("%.17g ", g);
        origin.singleBandGrid += placement->srcWkt;
    }
    impl.origins.push_back(std::move(origin));
    impl.pixels.push_back(std::move(pixels));
    impl.sources.push_back(std::move(loaded));
    return success();
}

/// Whether `top` is opaque (bilinear alpha 1) at every sample of `below` (every
/// k-th, at most about 1 M of them) that shows on the DEM's surface (`surface`: xmin,
/// ymin, xmax, ymax of its sample centres in its CRS; `belowGt` is `below`'s grid
/// there). False when no sample of `below` shows there.
bool hides(const ImageryLayer& top, const ImageryLayer& below, const std::array<double, 6>& belowGt,
           const std::array<double, 4>& surface) {
    const double samples = double(below.width()) * double(below.height());
    const int stride = std::max(1, int(std::ceil(std::sqrt(samples / 1.0e6))));
    bool any = false;
    for (int r = 0; r < below.height(); r += stride) {
        const double y = belowGt[3] + (r + 0.5) * belowGt[5];
        if (y < surface[1] || y > surface[3]) continue;
        for (int c = 0; c < below.width(); c += stride) {
            const double x = belowGt[0] + (c + 0.5) * belowGt[1];
            if (x < surface[0] || x > surface[2] || below.at(c, r).w == 0) continue;
            const glm::dvec2 world = below.xyFromSample() * glm::dvec2(c, r) + below.xyOffset();
            const auto seen = top.bilinear(world);
            if (!seen || seen->w < 0.999f) return false;
            any = true;
        }
    }
    return any;
}

/// One warning per layer that hides earlier ones completely over the DEM.
void warnOfHiddenSources(const DrapedImagery::Impl& impl, const DatasetInfo& info,
                         const std::function<void(const std::string&)>& warn) {
    const std::size_t n = impl.layers.size();
    // The surface spans the DEM's sample centres, half a pixel inside its extent.
    const auto& e = info.extentCrs;
    const std::array<double, 4> surface{e[0] + 0.5 * info.pixelSizeX, e[1] + 0.5 * info.pixelSizeY,
                                        e[2] - 0.5 * info.pixelSizeX, e[3] - 0.5 * info.pixelSizeY};
    std::vector<bool> hidden(n, false);
    for (std::size_t top = n; top-- > 1;) {
        std::vector<std::size_t> below;
        for (std::size_t k = 0; k < top; ++k)
            if (!hidden[k] &&
                hides(impl.layers[top], impl.layers[k], impl.origins[k].geoTransform, surface)) {
                hidden[k] = true;
                below.push_back(k);
            }
        if (below.empty()) continue;
        std::string names;
        bool sameGridBands = !impl.origins[top].singleBandGrid.empty();
        for (std::size_t k : below) {
            names += (names.empty() ? "" : ", ") + impl.origins[k].file;
            sameGridBands =
                sameGridBands && impl.origins[k].singleBandGrid == impl.origins[top].singleBandGrid;
        }
        std::string message = impl.origins[top].file + " hides " + names +
                              " completely over the DEM (later imagery lies on top)";
        if (sameGridBands) {
            // Every single-band file of that grid, in the order given: the bands to compose.
            std::vector<std::string> bandFiles;
            for (const auto& o : impl.origins)
                if (o.singleBandGrid == impl.origins[top].singleBandGrid)
                    bandFiles.push_back(o.file);
            message +=
                "; to show single-band files of one grid as R, G, B: --imagery-bands " +
                (bandFiles.size() == 3 ? bandFiles[0] + " " + bandFiles[1] + " " + bandFiles[2]
                                       : std::string("R.tif G.tif B.tif"));
        }
        warn(message);
    }
}

}  // namespace

Result<DrapedImagery> DrapedImagery::load(const std::vector<ImagerySource>& sources,
                                          const Dataset& dem, const ImageryLoadOptions& options) {
    using R = Result<DrapedImagery>;
    const auto start = SteadyClock::now();
    ensureGdalRegistered();
    DrapedImagery imagery;
    for (const auto& source : sources)
        if (auto ok = loadOne(source, dem, options, *imagery._impl); !ok)
            return R::failure(ok.error());
    if (options.warn) warnOfHiddenSources(*imagery._impl, dem.info(), options.warn);
    imagery._impl->prepareSeconds = secondsSince(start);
    return R(std::move(imagery));
}

Result<DrapedImagery> DrapedImagery::load(const std::vector<std::string>& files, const Dataset& dem,
                                          const ImageryLoadOptions& options) {
    std::vector<ImagerySource> sources;
    for (const auto& file : files) sources.push_back(ImagerySource{{file}, false});
    return load(sources, dem, options);
}

}  // namespace terracast::io
