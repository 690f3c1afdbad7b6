#include <terracast/io/Dataset.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <vector>

#include <gdal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <terracast/core/Timing.h>
#include <terracast/io/CacheDirectory.h>
#include <terracast/io/CacheFile.h>
#include <terracast/io/GdalError.h>
#include <terracast/io/GdalGeoReference.h>
#include <terracast/io/Limits.h>
#include <terracast/io/Mosaic.h>
#include <terracast/io/Progress.h>
#include <terracast/io/SourceFingerprint.h>

#include "VoidFill.h"

#include "IoSupport.h"

namespace terracast::io {

namespace fs = std::filesystem;

struct Dataset::Impl {
    DatasetInfo info;
    std::shared_ptr<GdalGeoReference> geo;
    HeightField heights;
    MinMaxPyramid pyramid;
    // Storage behind the views: a cache mapping, or memory (--no-cache).
    std::optional<CacheFile> cache;
    detail::AnonymousMemory samples;
    std::optional<OwnedPyramid> ownedPyramid;
    std::once_flag globeOnce;
    std::shared_ptr<const Globe> globe;
};

namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

/// "1.5 GiB", "12.0 MiB", "48.0 KiB": enough digits to tell sizes apart.
std::string gib(std::uint64_t bytes) {
    char text[32];
    const double b = double(bytes);
    if (b >= double(1ull << 30))
        std::snprintf(text, sizeof text, "%.1f GiB", b / double(1ull << 30));
    else if (b >= double(1ull << 20))
        std::snprintf(text, sizeof text, "%.1f MiB", b / double(1ull << 20));
    else
        std::snprintf(text, sizeof text, "%.1f KiB", b / 1024.0);
    return text;
}

std::uint64_t physicalMemoryBytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && pageSize > 0 ? std::uint64_t(pages) * std::uint64_t(pageSize) : 0;
}

std::optional<std::uint64_t> freeDiskBytes(const fs::path& dir) {
    struct statvfs st {};
    if (statvfs(dir.c_str(), &st) != 0) return std::nullopt;
    return std::uint64_t(st.f_bavail) * std::uint64_t(st.f_frsize);
}

/// The address space this process may still map (ulimit -v), if limited.
std::optional<std::uint64_t> addressSpaceLimit() {
    rlimit limit{};
    if (::getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return std::nullopt;
    return std::uint64_t(limit.rlim_cur);
}

/// Heights beyond this (DEM unit) are fill values such as ±1e30 or −3.4e38, not
/// terrain: they become holes. Camera heights have the same bound.
constexpr float kMaxPlausibleHeight = 1e8f;

struct SampleStats {
    std::uint64_t valid = 0;
    std::uint64_t implausible = 0;  ///< finite samples beyond kMaxPlausibleHeight
    double min = std::numeric_limits<double>::infinity();
    double max = -std::numeric_limits<double>::infinity();
};

/// Streams band 1 of the mosaic, one tile row (32 raster rows) at a time, into
/// `tiled` (HeightField's layout, tiledSampleCount floats; padding becomes NaN).
/// Nodata values, non-finite and implausible samples become NaN. `intact` is asked
/// after every tile row whether the storage is still sound (a cache temporary
/// truncated by someone else is not).
Result<SampleStats> readTiledSamples(const Mosaic& mosaic, float* tiled, bool showProgress,
                                     const std::function<Status()>& intact) {
    using R = Result<SampleStats>;
    GdalErrorCapture errors;
    const int w = mosaic.width, h = mosaic.height;
    const int tilesX = HeightField::tilesAcross(w);
    const int rowStride = tilesX * HeightField::kTileSize;
    GDALRasterBandH band = GDALGetRasterBand(static_cast<GDALDatasetH>(mosaic.dataset.get()), 1);
    const bool hasNodata = mosaic.nodata.has_value() && !std::isnan(*mosaic.nodata);
    const float nodata = hasNodata ? float(*mosaic.nodata) : 0.0f;

    SampleStats stats;
    Progress progress("terracast: reading " + mosaic.name, showProgress);
    std::vector<float> rows(std::size_t(w) * HeightField::kTileSize);
    for (int row0 = 0; row0 < h; row0 += HeightField::kTileSize) {
        const int count = std::min(HeightField::kTileSize, h - row0);
        if (GDALRasterIO(band, GF_Read, 0, row0, w, count, rows.data(), w, count, GDT_Float32, 0,
                         0) != CE_None)
            return R::failure(mosaic.name + ": reading rows " + std::to_string(row0) + ".." +
                              std::to_string(row0 + count - 1) + " failed" +
                              (errors.lastError().empty()
                                   ? std::string(" (file truncated or corrupt?)")
                                   : errors.detail()));
        for (int r = 0; r < HeightField::kTileSize; ++r) {
            const int j = row0 + r;
            for (int i = 0; i < rowStride; ++i) {
                float v = kNaNf;
                if (r < count && i < w) {
                    v = rows[std::size_t(r) * std::size_t(w) + std::size_t(i)];
                    if (!std::isfinite(v) || (hasNodata && v == nodata)) {
                        v = kNaNf;
                    } else if (std::abs(v) > kMaxPlausibleHeight) {
                        v = kNaNf;
                        ++stats.implausible;
                    } else {
                        ++stats.valid;
                        stats.min = std::min(stats.min, double(v));
                        stats.max = std::max(stats.max, double(v));
                    }
                }
                tiled[HeightField::tiledIndex(i, j, tilesX)] = v;
            }
        }
        if (auto ok = intact(); !ok) return R::failure(ok.error());
        progress.update(double(row0 + count) / double(h));
    }
    if (stats.valid == 0)
        return R::failure(mosaic.name + ": every sample is nodata" +
                          (stats.implausible ? " or an implausible height (|h| > 1e8)" : ""));
    return R(stats);
}

void warnImplausible(const Mosaic& mosaic, const SampleStats& stats,
                     const std::function<void(const std::string&)>& warn) {
    if (stats.implausible)
        warn(mosaic.name + ": " + std::to_string(stats.implausible) +
             " samples with implausible heights (|h| > 1e8, fill values?) are treated as holes");
}

CacheMetadata metadataFor(const Mosaic& mosaic, const SourceFingerprint& fp, int pyramidTileLog2) {
    CacheMetadata meta;
    meta.width = mosaic.width;
    meta.height = mosaic.height;
    meta.pyramidTileLog2 = pyramidTileLog2;
    meta.geoTransform = mosaic.geoTransform;
    meta.nodata = mosaic.declaredNodata;
    meta.crsWkt = mosaic.crsWkt;
    meta.fingerprint = fp.text;
    meta.heightUnit = mosaic.heightUnit;
    for (const auto& note : mosaic.notes) meta.notes += note + "\n";
    return meta;
}

void fillInfo(DatasetInfo& info, const CacheMetadata& meta, const GdalGeoReference& geo) {
    info.width = meta.width;
    info.height = meta.height;
    info.hasCrs = !meta.crsWkt.empty();
    info.crsWkt = meta.crsWkt;
    const CrsDescription crs = describeCrs(meta.crsWkt);
    info.crsName = crs.name;
    info.epsg = crs.epsg;
    info.epsgConfidence = crs.epsgConfidence;
    info.geographicCrs = crs.geographic;
    const auto& gt = meta.geoTransform;
    info.geoTransform = gt;
    info.pixelSizeX = std::hypot(gt[1], gt[4]);
    info.pixelSizeY = std::hypot(gt[2], gt[5]);
    const double w = meta.width, h = meta.height;
    auto crsAt = [&](double px, double py) {  // pixel-edge coordinates
        return glm::dvec2(gt[0] + gt[1] * px + gt[2] * py, gt[3] + gt[4] * px + gt[5] * py);
    };
    info.extentCrs = {
        std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    info.extentLonLat = info.extentCrs;
    auto grow = [](std::array<double, 4>& e, glm::dvec2 p) {
        if (std::isnan(p.x) || std::isnan(p.y)) return;
        e[0] = std::min(e[0], p.x);
        e[1] = std::min(e[1], p.y);
        e[2] = std::max(e[2], p.x);
        e[3] = std::max(e[3], p.y);
    };
    // Corners and edge points: a projected grid's edges are curves in lon/lat.
    constexpr int kSteps = 32;
    for (int k = 0; k <= kSteps; ++k) {
        const double t = double(k) / kSteps;
        for (const glm::dvec2 p :
             {crsAt(t * w, 0), crsAt(t * w, h), crsAt(0, t * h), crsAt(w, t * h)}) {
            grow(info.extentCrs, p);
            grow(info.extentLonLat, geo.lonLatFromCrs(p));
        }
    }
    info.minHeight = meta.minHeight;
    info.maxHeight = meta.maxHeight;
    info.nodata = meta.nodata;
    info.nodataFraction = 1.0 - double(meta.validCount) / (w * h);
    info.heightUnit = meta.heightUnit.empty() ? "m" : meta.heightUnit;
}

}  // namespace

Result<Dataset> Dataset::open(const std::vector<std::string>& files, const OpenOptions& options) {
    using R = Result<Dataset>;
    const auto start = SteadyClock::now();
    ensureGdalRegistered();
    GdalErrorCapture errors;
    const auto warn = options.warn ? options.warn : [](const std::string&) {};
    if (files.empty()) return R::failure("no DEM files given");
    if (options.pyramidTileLog2 < 0 || options.pyramidTileLog2 > 12)
        return R::failure("pyramid tile size 2^" + std::to_string(options.pyramidTileLog2) +
                          " is out of range (2^0 .. 2^12)");
    // 1. Every file GDAL will read: sources, sidecars, VRT members (none of them a
    //    FIFO or device), with size, times and inode.
    auto fp = fingerprintSources(files);
    if (!fp) return R::failure(fp.error());
    if (!(options.fillVoidsCells >= 0.0 && options.fillVoidsCells <= 1e6))
        return R::failure("--fill-voids " + std::to_string(options.fillVoidsCells) +
                          ": the search distance must be in 0..1000000 cells");
    // Filled samples are another dataset: their own cache name and fingerprint.
    std::vector<std::string> cacheKey = fp->canonicalPaths;
    if (options.fillVoidsCells > 0) {
        char fill[64];
        std::snprintf(fill, sizeof fill, "fill-voids=%.9g", options.fillVoidsCells);
        cacheKey.emplace_back(fill);
        fp->text += std::string("\n") + fill;
    }

    auto impl = std::make_unique<Impl>();
    impl->info.sources = files;
    std::optional<CacheDirectory> cacheDir;
    if (options.useCache) cacheDir = openCacheDirectory(options.cacheDir, warn);
    std::optional<fs::path> cachePath;
    if (cacheDir)
        cachePath = cacheFilePath(cacheDir->path, cacheKey, options.pyramidTileLog2);
    bool canWrite = cacheDir && cacheDir->writable;
    bool warned = false;  // one warning per open about the cache

    auto finish = [&](const CacheMetadata& meta) -> R {
        const std::string name = files.size() == 1 ? files.front() : files.front() + " (mosaic)";
        auto geo =
            GdalGeoReference::create(name, meta.crsWkt, meta.geoTransform, meta.width, meta.height);
        if (!geo) return R::failure(geo.error());
        impl->geo = std::move(geo).value();
        fillInfo(impl->info, meta, *impl->geo);
        if (meta.crsWkt.empty()) warn(name + " has no CRS: rendering in pixel units");
        impl->info.prepareSeconds = secondsSince(start);
        return R(Dataset(std::move(impl)));
    };
    auto useCache = [&](CacheFile file, bool hit) {
        impl->cache.emplace(std::move(file));
        impl->heights = impl->cache->heights();
        impl->pyramid = impl->cache->pyramid();
        if (impl->cache->unsavedReason().empty()) {
            impl->info.cachePath = impl->cache->path().string();
            impl->info.cacheWritable = canWrite;
        }
        impl->info.cacheHit = hit;
    };

    // 2. An existing cache that checks out (a read-only directory is fine). Only a
    //    regular file is opened: a directory, FIFO or device there is not a cache.
    if (cachePath) {
        struct stat st {};
        if (::stat(cachePath->c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
            warn("cache path " + cachePath->string() + " is " +
                 (S_ISDIR(st.st_mode) ? "a directory" : "not a regular file") +
                 ", not a cache: keeping the data in memory");
            warned = true;
            canWrite = false;
        } else if (::lstat(cachePath->c_str(), &st) == 0) {
            auto mapped = CacheFile::map(*cachePath, fp->text, options.pyramidTileLog2);
            if (mapped) {
                useCache(std::move(mapped).value(), true);
                const CacheMetadata meta = impl->cache->metadata();
                for (std::size_t at = 0; at < meta.notes.size();) {
                    const auto end = meta.notes.find('\n', at);
                    warn(meta.notes.substr(at, end - at));
                    at = end == std::string::npos ? meta.notes.size() : end + 1;
                }
                return finish(meta);
            }
            warn("cache " + cachePath->string() + " was corrupt/stale, " +
                 (canWrite ? "rebuilding (" + mapped.error() + ")"
                           : "and its directory " + cacheDir->whyNotWritable + " (" +
                                 mapped.error() + "): keeping the data in memory"));
            warned = true;
        }
    }
    // 3. Describe the sources as one raster; far-apart files fail here, before any
    //    sample is read or cache space reserved.
    auto mosaicResult = openMosaic(files, {options.allowSparseMosaic});
    if (!mosaicResult) return R::failure(mosaicResult.error());
    const Mosaic& mosaic = mosaicResult.value();
    for (const auto& note : mosaic.notes) warn(note);
    const int w = mosaic.width, h = mosaic.height;
    if (auto ok = checkGridSize(mosaic.name, w, h); !ok) return R::failure(ok.error());
    CacheMetadata meta = metadataFor(mosaic, fp.value(), options.pyramidTileLog2);
    // --fill-voids on freshly read samples; their statistics follow.
    auto fillIfAsked = [&](const Mosaic& m, float* tiled, SampleStats& stats) -> Status {
        if (!(options.fillVoidsCells > 0)) return success();
        auto filled = detail::fillVoids(tiled, m.width, m.height, options.fillVoidsCells,
                                        options.showProgress, m.name);
        if (!filled) return Status::failure(filled.error());
        stats.valid = filled->valid;
        stats.min = filled->min;
        stats.max = filled->max;
        char text[256];
        std::snprintf(text, sizeof text,
                      "%s: --fill-voids filled %llu void samples (GDAL FillNodata, up to %.9g "
                      "cells away); %llu remain",
                      m.name.c_str(), static_cast<unsigned long long>(filled->filled),
                      options.fillVoidsCells, static_cast<unsigned long long>(filled->remaining));
        warn(text);
        return success();
    };
    const CacheLayout layout = CacheLayout::make(meta);

    if (cacheDir && !canWrite && !warned) {
        warn("cache directory " + cacheDir->path.string() + " " + cacheDir->whyNotWritable +
             ": keeping the data in memory");
        warned = true;
    }
    if (cachePath && canWrite) {
        const auto freeBytes = freeDiskBytes(cachePath->parent_path());
        if (freeBytes && *freeBytes < layout.fileBytes + (64u << 20)) {
            warn("cache directory " + cachePath->parent_path().string() + " has " +
                 gib(*freeBytes) + " free, the cache needs " + gib(layout.fileBytes) +
                 ": keeping the data in memory");
            canWrite = false;
        }
    }
    // 4. Build the cache: filled in place, committed, and used as mapped.
    if (cachePath && canWrite) {
        auto writer = CacheWriter::create(*cachePath, meta);
        if (!writer) {
            warn("cannot write cache (" + writer.error() + "): keeping the data in memory");
        } else {
            auto stats = readTiledSamples(mosaic, writer->samples(), options.showProgress,
                                          [&] { return writer->checkIntact(); });
            if (!stats && writer->checkIntact()) return R::failure(stats.error());
            if (stats)
                if (auto ok = fillIfAsked(mosaic, writer->samples(), stats.value()); !ok)
                    return R::failure(ok.error());
            if (stats) {
                warnImplausible(mosaic, stats.value(), warn);
                meta.validCount = stats->valid;
                meta.minHeight = stats->min;
                meta.maxHeight = stats->max;
                const HeightField written(w, h, writer->samples());
                const PyramidLayout pyramidLayout =
                    PyramidLayout::make(w, h, options.pyramidTileLog2);
                const std::vector<MinMax> nodes = buildPyramidNodes(written, pyramidLayout);
                std::memcpy(writer->nodes(), nodes.data(), nodes.size() * sizeof(MinMax));
                auto committed = writer->commit(meta);
                if (committed) {
                    if (!committed->unsavedReason().empty())
                        warn("cannot save the cache (" + committed->unsavedReason() +
                             "): keeping the data in memory");
                    useCache(std::move(committed).value(), false);
                    return finish(meta);
                }
                warn("cannot write cache (" + committed.error() + "): keeping the data in memory");
            } else {
                warn("cannot write cache (" + stats.error() + "): keeping the data in memory");
            }
        }
    }

    // 5. In memory (--no-cache, or no usable cache directory). The buffer's pages
    //    cost nothing until a read fills them.
    const std::uint64_t sampleBytes = layout.sampleCount * sizeof(float);
    const std::uint64_t memory = physicalMemoryBytes();
    if (memory && layout.fileBytes > memory / 10 * 8)
        return R::failure(mosaic.name + ": its samples need " + gib(layout.fileBytes) +
                          ", more than this machine's memory (" + gib(memory) + ")");
    if (const auto limit = addressSpaceLimit(); limit && sampleBytes > *limit)
        return R::failure(
            mosaic.name + ": its samples need " + gib(sampleBytes) +
            ", more than the address space this process may use (ulimit -v: " + gib(*limit) + ")");
    impl->samples = detail::AnonymousMemory(std::size_t(sampleBytes));
    if (!impl->samples.data())
        return R::failure(mosaic.name + ": cannot allocate " + gib(sampleBytes) +
                          " for its samples");
    auto* samples = static_cast<float*>(impl->samples.data());
    auto stats = readTiledSamples(mosaic, samples, options.showProgress, [] { return success(); });
    if (!stats) return R::failure(stats.error());
    if (auto ok = fillIfAsked(mosaic, samples, stats.value()); !ok) return R::failure(ok.error());
    warnImplausible(mosaic, stats.value(), warn);
    meta.validCount = stats->valid;
    meta.minHeight = stats->min;
    meta.maxHeight = stats->max;
    impl->heights = HeightField(w, h, samples);
    impl->ownedPyramid.emplace(impl->heights, options.pyramidTileLog2);
    impl->pyramid = impl->ownedPyramid->view();
    return finish(meta);
}

Dataset::Dataset(std::unique_ptr<Impl> impl) : _impl(std::move(impl)) {}
Dataset::Dataset(Dataset&&) noexcept = default;
Dataset& Dataset::operator=(Dataset&&) noexcept = default;
Dataset::~Dataset() = default;

const HeightField& Dataset::heights() const { return _impl->heights; }
const MinMaxPyramid& Dataset::pyramid() const { return _impl->pyramid; }
const DatasetInfo& Dataset::info() const { return _impl->info; }
const GeoReference& Dataset::geo() const { return *_impl->geo; }
GridFrame Dataset::gridFrame(double exaggeration) const {
    return _impl->geo->gridFrame(exaggeration);
}

const Globe* Dataset::globe() const {
    if (!_impl->geo->hasCrs()) return nullptr;
    std::call_once(_impl->globeOnce, [&] {
        _impl->globe = Globe::create(*_impl->geo, _impl->info.width, _impl->info.height);
    });
    return _impl->globe.get();
}

Terrain Dataset::terrain(double exaggeration, const EarthModel& earth) const {
    Terrain t{_impl->heights, _impl->pyramid, gridFrame(exaggeration)};
    if (earth.round) {
        t.globe = globe();
        t.refraction = t.globe ? earth.refraction : 0.0;
    }
    return t;
}

World Dataset::world(const Terrain& terrain) const {
    if (terrain.globe) return World::round(*_impl->geo, *terrain.globe, terrain.frame);
    return World::flat(*_impl->geo, terrain.frame);
}

std::optional<double> Dataset::heightAt(double lonDeg, double latDeg) const {
    return surfaceHeightAt(_impl->heights, World::flat(*_impl->geo, gridFrame(1.0)), lonDeg,
                           latDeg);
}

}  // namespace terracast::io
