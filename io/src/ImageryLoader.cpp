// Imagery draped over a DEM: GDAL reads any raster, picks or expands its bands,
// warps it to the DEM's CRS over the DEM's extent at the source's own resolution,
// and the RGBA8 result is cached memory-mapped beside the DEM's cache.
#include <terracast/io/ImageryLoader.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <terracast/io/GdalError.h>

#include <terracast/io/InputFile.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/Mosaic.h>
#include <terracast/io/Progress.h>
#include <terracast/io/SourceFingerprint.h>
#include <terracast/io/StagedFile.h>

#include "BlockChecksum.h"
#include "IoSupport.h"
#include "MappedTemp.h"

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

/// Imagery cache file: magic "TRCIMAGE", u32 version, u32 header bytes, i32 width,
/// i32 height, f64 geotransform[6], u64 pixel offset, u64 checksum offset, u64 file
/// bytes, string fingerprint (u32 length + bytes), u64 XXH3 of the checksum table,
/// u64 XXH3 of the header bytes before it; then RGBA8 samples row-major at a
/// 4096-aligned offset; then at a 4096-aligned offset the XXH3 of each 1 MiB block
/// of the pixels (BlockChecksum.h), all verified before the pixels are used.
constexpr char kImageryMagic[8] = {'T', 'R', 'C', 'I', 'M', 'A', 'G', 'E'};
constexpr std::uint32_t kImageryFormatVersion = 2;
constexpr std::uint64_t kAlignment = 4096;
/// The warped grid is capped: a 1 m image over a continent would not fit anywhere.
constexpr int kMaxSide = 16384;
constexpr double kMaxPixels = double(1 << 28);

std::uint64_t alignUp(std::uint64_t v) { return (v + kAlignment - 1) / kAlignment * kAlignment; }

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

using detail::toWkt;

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

/// The bands to read from a source, and how they are interpreted.
struct BandChoice {
    std::vector<int> bands;  ///< 1-based
    bool palette = false;    ///< bands[0] is paletted: expand to RGBA
    bool alpha = false;      ///< the last band is alpha
    std::string note;        ///< a guess the user should hear about, or empty
};

std::string joinBands(const std::vector<int>& bands) {
    std::string s;
    for (int b : bands) {
        if (!s.empty()) s += ',';
        s += std::to_string(b);
    }
    return s;
}

Result<BandChoice> chooseBands(GDALDatasetH ds, const std::string& file,
                               const std::vector<int>& requested) {
    using R = Result<BandChoice>;
    const int count = GDALGetRasterCount(ds);
    if (count < 1) return R::failure(file + ": has no raster band");
    BandChoice c;
    if (!requested.empty()) {
        if (requested.size() > 4 || requested.size() == 0)
            return R::failure("--bands " + joinBands(requested) +
                              ": give 1 (grey), 2 (grey, alpha), 3 (R,G,B) or 4 (R,G,B,A) bands");
        for (int b : requested)
            if (b < 1 || b > count)
                return R::failure(file + ": --bands " + joinBands(requested) + ": it has " +
                                  std::to_string(count) + " band" + (count == 1 ? "" : "s"));
        c.bands = requested;
        c.alpha = requested.size() == 2 || requested.size() == 4;
    } else {
        int red = 0, green = 0, blue = 0, alpha = 0, gray = 0;
        for (int b = count; b >= 1; --b) {
            switch (GDALGetRasterColorInterpretation(GDALGetRasterBand(ds, b))) {
                case GCI_RedBand:
                    red = b;
                    break;
                case GCI_GreenBand:
                    green = b;
                    break;
                case GCI_BlueBand:
                    blue = b;
                    break;
                case GCI_AlphaBand:
                    alpha = b;
                    break;
                case GCI_GrayIndex:
                    gray = b;
                    break;
                default:
                    break;
            }
        }
        if (red && green && blue) {
            c.bands = {red, green, blue};
        } else if (count >= 3 && !(gray && alpha && count == 2)) {
            c.bands = {1, 2, 3};
        } else {
            c.bands = {gray ? gray : 1};
            if (count == 2 && !alpha)
                c.note = file + ": 2 bands and no colour interpretation: showing band " +
                         std::to_string(c.bands[0]) + " as grey (choose with --bands)";
        }
        if (alpha && std::find(c.bands.begin(), c.bands.end(), alpha) == c.bands.end()) {
            c.bands.push_back(alpha);
            c.alpha = true;
        }
    }
    if (c.bands.size() == 1 && GDALGetRasterColorTable(GDALGetRasterBand(ds, c.bands[0])))
        c.palette = true;
    for (int b : c.bands) {
        const GDALDataType type = GDALGetRasterDataType(GDALGetRasterBand(ds, b));
        if (GDALDataTypeIsComplex(type))
            return R::failure(file + ": band " + std::to_string(b) +
                              " holds complex numbers, not colours");
    }
    return R(std::move(c));
}

/// Per colour band: value v becomes 255 · (v − lo) / (hi − lo), clamped.
struct Stretch {
    bool identity = true;
    double lo = 0, hi = 255;
};

/// The lowPercent and highPercent percentiles of a band's valid samples (GDAL's mask:
/// nodata, alpha, NaN excluded). Exact up to 4 M pixels; larger bands are read
/// decimated to about 4 M pixels (GDAL's overviews or nearest subsampling). Reads
/// only: unlike GDAL's statistics, this writes no .aux.xml beside the source.
Stretch percentileStretch(GDALRasterBandH band, double lowPercent, double highPercent) {
    Stretch s;
    s.identity = false;
    GdalErrorCapture quiet;
    const int w = GDALGetRasterBandXSize(band), h = GDALGetRasterBandYSize(band);
    constexpr double kMaxSamples = 4.0 * 1024 * 1024;
    const double f = std::max(1.0, std::sqrt(double(w) * double(h) / kMaxSamples));
    const int ow = std::max(1, int(w / f)), oh = std::max(1, int(h / f));
    std::vector<float> values(std::size_t(ow) * std::size_t(oh));
    std::vector<std::uint8_t> mask(values.size(), 255);
    if (GDALRasterIO(band, GF_Read, 0, 0, w, h, values.data(), ow, oh, GDT_Float32, 0, 0) !=
        CE_None) {
        s.hi = 1;
        return s;
    }
    if (GDALGetMaskFlags(band) != GMF_ALL_VALID &&
        GDALRasterIO(GDALGetMaskBand(band), GF_Read, 0, 0, w, h, mask.data(), ow, oh, GDT_Byte, 0,
                     0) != CE_None)
        std::fill(mask.begin(), mask.end(), std::uint8_t(255));
    std::size_t n = 0;
    for (std::size_t k = 0; k < values.size(); ++k)
        if (mask[k] != 0 && std::isfinite(values[k])) values[n++] = values[k];
    values.resize(n);
    if (n == 0) {
        s.hi = 1;
        return s;
    }
    auto percentile = [&](double p) {
        const auto at = std::min(n - 1, std::size_t(std::max(0.0, p / 100.0 * double(n))));
        std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(at), values.end());
        return double(values[at]);
    };
    s.lo = percentile(lowPercent);
    s.hi = percentile(highPercent);
    if (!(s.hi > s.lo)) s.hi = s.lo + 1.0;
    return s;
}

std::uint8_t toByte(double v) {
    if (!(v > 0.0)) return 0;
    if (v >= 255.0) return 255;
    return std::uint8_t(std::lround(v));
}

/// The warped grid of one source in the DEM's CRS.
struct TargetGrid {
    int width = 0, height = 0;
    std::array<double, 6> gt{};
    std::string resampling;
    bool downsampled = false;
    double ownResolution = 0;  ///< the source's resolution in the DEM's CRS units
};

/// One RGBA8 image, mapped from a cache file or owned.
struct Pixels {
    std::vector<std::uint8_t> owned;
    MappedFile map;
    const std::uint8_t* data = nullptr;
};

/// Where the blocks of an imagery cache file sit.
struct ImageryLayout {
    std::uint32_t headerBytes = 0;
    std::uint64_t pixelOffset = 0;
    std::uint64_t pixelBytes = 0;
    std::uint64_t checksumOffset = 0;
    std::uint64_t checksumCount = 0;
    std::uint64_t fileBytes = 0;
};

ImageryLayout imageryLayout(const std::string& fingerprint, const TargetGrid& grid) {
    ImageryLayout l;
    l.headerBytes = std::uint32_t(8 + 4 + 4 + 8 + 48 + 8 + 8 + 8 + 4 + fingerprint.size() + 16);
    l.pixelOffset = alignUp(l.headerBytes);
    l.pixelBytes = 4ull * std::uint64_t(grid.width) * std::uint64_t(grid.height);
    l.checksumOffset = alignUp(l.pixelOffset + l.pixelBytes);
    l.checksumCount = detail::checksumBlockCount(l.pixelBytes);
    l.fileBytes = l.checksumOffset + 8 * l.checksumCount;
    return l;
}

std::vector<unsigned char> encodeHeader(const TargetGrid& grid, const ImageryLayout& l,
                                        const std::string& fingerprint, std::uint64_t tableHash) {
    std::vector<unsigned char> b;
    b.reserve(l.headerBytes);
    auto put = [&b](const void* p, std::size_t n) {
        const std::size_t at = b.size();
        b.resize(at + n);
        if (n > 0) std::memcpy(b.data() + at, p, n);
    };
    put(kImageryMagic, 8);
    put(&kImageryFormatVersion, 4);
    put(&l.headerBytes, 4);
    const std::int32_t wh[2] = {grid.width, grid.height};
    put(wh, 8);
    put(grid.gt.data(), 48);
    put(&l.pixelOffset, 8);
    put(&l.checksumOffset, 8);
    put(&l.fileBytes, 8);
    const auto n = std::uint32_t(fingerprint.size());
    put(&n, 4);
    put(fingerprint.data(), fingerprint.size());
    put(&tableHash, 8);
    const std::uint64_t sum = detail::hash64(b.data(), b.size());
    put(&sum, 8);
    return b;
}

/// Maps a cache file when its header, size, fingerprint and checksums check out.
bool mapCache(const fs::path& path, const std::string& fingerprint, const TargetGrid& grid,
              Pixels& out) {
    struct stat named {};
    if (::stat(path.c_str(), &named) != 0 || !S_ISREG(named.st_mode)) return false;
    auto fd = openRegularInput(path, "an imagery cache");
    if (!fd) return false;
    const ImageryLayout l = imageryLayout(fingerprint, grid);
    struct stat st {};
    if (::fstat(fd->get(), &st) != 0 || std::uint64_t(st.st_size) != l.fileBytes) return false;
    std::vector<unsigned char> header(l.headerBytes);
    if (::pread(fd->get(), header.data(), l.headerBytes, 0) != ssize_t(l.headerBytes)) return false;
    std::uint64_t tableHash = 0;
    std::memcpy(&tableHash, header.data() + l.headerBytes - 16, 8);
    if (header != encodeHeader(grid, l, fingerprint, tableHash)) return false;
    auto mapping =
        MappedFile::map(fd->get(), path, std::size_t(l.fileBytes), MappedFile::Access::ReadOnly);
    if (!mapping) return false;
    const unsigned char* base = mapping->data();
    const auto* table = reinterpret_cast<const std::uint64_t*>(base + l.checksumOffset);
    if (detail::hash64(table, 8 * l.checksumCount) != tableHash ||
        !detail::blocksMatch(base + l.pixelOffset, l.pixelBytes, table) || mapping->faulted())
        return false;
    out.map = std::move(mapping).value();
    out.data = out.map.data() + l.pixelOffset;
    return true;
}

/// Writes `rgba` as a cache file (a safe temporary, checksums, fsync, rename) and
/// maps it into `out`. False, with `why`, on failure (the caller keeps `rgba`).
bool writeCache(const fs::path& path, const std::string& fingerprint, const TargetGrid& grid,
                const std::vector<std::uint8_t>& rgba, Pixels& out, std::string& why) {
    const ImageryLayout l = imageryLayout(fingerprint, grid);
    if (rgba.size() != l.pixelBytes) {
        why = path.string() + ": pixel count does not match the grid";
        return false;
    }
    removeStaleTemporaries(path);
    auto temp = detail::MappedTemp::create(path, l.fileBytes, "the imagery cache");
    if (!temp) {
        why = temp.error();
        return false;
    }
    unsigned char* base = temp->data();
    std::memcpy(base + l.pixelOffset, rgba.data(), rgba.size());
    const auto sums = detail::blockChecksums(base + l.pixelOffset, l.pixelBytes);
    std::memcpy(base + l.checksumOffset, sums.data(), 8 * sums.size());
    const auto header =
        encodeHeader(grid, l, fingerprint, detail::hash64(sums.data(), 8 * sums.size()));
    std::memcpy(base, header.data(), header.size());
    auto committed = temp->commit();
    if (!committed || !committed->saved) {
        why = committed ? committed->whyNotSaved : committed.error();
        return false;
    }
    out.map = std::move(committed->mapping);
    out.data = out.map.data() + l.pixelOffset;
    return true;
}

}  // namespace

struct Imagery::Impl {
    std::vector<std::unique_ptr<Pixels>> pixels;
    std::vector<ImageryLayer> layers;
    std::vector<ImagerySourceInfo> sources;
    double prepareSeconds = 0;
};

Imagery::Imagery() : _impl(std::make_unique<Impl>()) {}
Imagery::Imagery(Imagery&&) noexcept = default;
Imagery& Imagery::operator=(Imagery&&) noexcept = default;
Imagery::~Imagery() = default;
const std::vector<ImageryLayer>& Imagery::layers() const { return _impl->layers; }
const std::vector<ImagerySourceInfo>& Imagery::sources() const { return _impl->sources; }
double Imagery::prepareSeconds() const { return _impl->prepareSeconds; }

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

/// What loadOne decided for a source: its bands, CRS and warped grid.
struct SourcePlan {
    BandChoice bands;
    bool expand = false;  ///< a paletted band, expanded to RGBA
    int colourBands = 3;  ///< 1 (grey) or 3
    std::string srcWkt;   ///< the source's CRS (the DEM's when it has none)
    TargetGrid grid;
    std::array<double, 4> extent{};  ///< the warped grid's xmin, ymin, xmax, ymax (DEM CRS)
};

/// Selects (or expands) the source's bands in a /vsimem/ VRT, warps it to `plan`'s
/// grid in the DEM's CRS, and reads it as RGBA8 (stretching bands wider than 8 bits).
/// `covered` counts samples with alpha > 0; `description` gets the stretch ranges.
Status warpToRgba(GDALDatasetH ds, const std::string& file, const SourcePlan& plan,
                  const std::string& demWkt, const ImageryOptions& options,
                  std::vector<std::uint8_t>& rgba, std::uint64_t& covered,
                  std::string& description) {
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
        .add(plan.extent[0])
        .add(plan.extent[1])
        .add(plan.extent[2])
        .add(plan.extent[3]);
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

    rgba.assign(4ull * std::size_t(plan.grid.width) * std::size_t(plan.grid.height), 0);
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
                    rgba.data() +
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
                    const Stretch& s = stretches[std::size_t(b)];
                    const double x = double(v[b]);
                    out[k] = s.identity ? toByte(x) : toByte(255.0 * (x - s.lo) / (s.hi - s.lo));
                }
            }
        progress.update(double(row0 + rows) / double(plan.grid.height));
    }
    return success();
}

ImagerySourceInfo skippedSource(const std::string& file) {
    ImagerySourceInfo info;
    info.file = file;
    return info;
}

/// Loads one source into `impl` (or warns and skips it). Errors name the file.
Status loadOne(const std::string& file, const Dataset& dem, const ImageryOptions& options,
               Imagery::Impl& impl) {
    const auto warn = options.warn ? options.warn : [](const std::string&) {};
    GdalErrorCapture errors;
    auto fp = fingerprintSources({file});
    if (!fp) return Status::failure(fp.error());
    GdalDatasetPtr src(GDALOpenEx(gdalPathFor(file).c_str(),
                                  GDAL_OF_RASTER | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR,
                                  nullptr, nullptr, nullptr));
    auto* ds = static_cast<GDALDatasetH>(src.get());
    if (!ds) return Status::failure(file + ": not a raster GDAL can read" + errors.detail());
    const int srcW = GDALGetRasterXSize(ds), srcH = GDALGetRasterYSize(ds);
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
            return Status::failure(file + ": no transformation from its CRS (" + crsLabel(srcWkt) +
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

    auto bands = chooseBands(ds, file, options.bands);
    if (!bands) return Status::failure(bands.error());
    if (!bands->note.empty()) warn(bands->note);

    // Which part of the source lies over the DEM: the DEM's extent in the source's
    // pixel space (the DEM is local, so its transform is well-behaved), clipped.
    Box demBox;
    demBox.minX = info.extentCrs[0];
    demBox.minY = info.extentCrs[1];
    demBox.maxX = info.extentCrs[2];
    demBox.maxY = info.extentCrs[3];
    const Box demInSrc = transformBox(demBox, demToSrc.get());
    double inv[6];
    if (!GDALInvGeoTransform(srcGt.data(), inv))
        return Status::failure(file + ": its geotransform is not invertible");
    Box window;  // source pixel space
    for (double x : {demInSrc.minX, demInSrc.maxX})
        for (double y : {demInSrc.minY, demInSrc.maxY})
            window.grow(inv[0] + inv[1] * x + inv[2] * y, inv[3] + inv[4] * x + inv[5] * y);
    Box full;
    full.minX = 0;
    full.minY = 0;
    full.maxX = srcW;
    full.maxY = srcH;
    const Box clipped = window.empty() ? Box{} : window.intersect(full);
    auto lonLatText = [](const std::array<double, 4>& e) {
        return std::string(CPLSPrintf("lon %.4f..%.4f, lat %.4f..%.4f", e[0], e[2], e[1], e[3]));
    };
    auto skipNoOverlap = [&]() {
        warn(file + " does not overlap the DEM (which covers " + lonLatText(info.extentLonLat) +
             "): ignored, the tint shows instead");
        impl.sources.push_back(skippedSource(file));
        return success();
    };
    if (clipped.empty()) return skipNoOverlap();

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
    const Box footprint = transformBox(clippedSrcCrs, srcToDem.get());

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
        if (srcToDem) srcToDem->Transform(3, xs, ys, nullptr, ok);
        if (!(ok[0] && ok[1] && ok[2]))
            return Status::failure(file + ": cannot transform it to the DEM's CRS (" +
                                   crsLabel(info.crsWkt) + ")" + errors.detail());
        resX = std::hypot(xs[1] - xs[0], ys[1] - ys[0]);
        resY = std::hypot(xs[2] - xs[0], ys[2] - ys[0]);
        // Square pixels of the same area: the warp neither stretches nor squeezes.
        const double res = std::sqrt(resX * resY);
        resX = resY = res;
    }
    if (!(resX > 0.0 && resY > 0.0 && std::isfinite(resX) && std::isfinite(resY)))
        return Status::failure(file + ": cannot find its resolution in the DEM's CRS");
    grid.ownResolution = std::sqrt(resX * resY);

    // Over the DEM's extent plus a margin of one image pixel (bilinear sampling at
    // the DEM's border needs the neighbours), within the source's footprint.
    Box wanted = demBox;
    wanted.minX -= resX;
    wanted.maxX += resX;
    wanted.minY -= resY;
    wanted.maxY += resY;
    Box target = wanted.intersect(footprint);
    if (target.empty()) return skipNoOverlap();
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
        if (w <= kMaxSide && h <= kMaxSide && w * h <= kMaxPixels) {
            grid.width = std::max(1, int(w));
            grid.height = std::max(1, int(h));
            break;
        }
        scale *= 1.25;
        grid.downsampled = true;
    }
    grid.gt = {e[0], resX * scale, 0.0, e[3], 0.0, -resY * scale};
    // Cubic keeps the image's own detail through the warp, so that sampling it bilinearly
    // afterwards comes closest to sampling the source bilinearly (on Landsat in EPSG:4326
    // over a UTM DEM: mean 0.66 levels off, against 0.90 for a bilinear warp).
    grid.resampling = grid.downsampled ? "average" : (sameCrs && northUp ? "near" : "cubic");
    if (grid.downsampled)
        warn(file + ": warped at " + CPLSPrintf("%.6g", resX * scale) + " instead of its own " +
             CPLSPrintf("%.6g", resX) + " CRS units per pixel (at most " +
             std::to_string(kMaxSide) + " pixels a side over the DEM)");

    // The description and the cache identity (the stretch follows from the source and
    // the percentiles, both in it).
    const bool expand = bands->palette;
    const int colourBands = expand ? 3 : int(bands->bands.size()) - (bands->alpha ? 1 : 0);
    bool wide = false;
    for (int k = 0; k < colourBands && !expand; ++k)
        wide = wide || GDALGetRasterDataType(GDALGetRasterBand(ds, bands->bands[std::size_t(k)])) !=
                           GDT_Byte;
    std::string description = "bands " + joinBands(bands->bands) + (expand ? " (palette)" : "");
    if (wide)
        description += CPLSPrintf(", stretched %g-%g %%", options.stretchLowPercent,
                                  options.stretchHighPercent);
    description += ", " + grid.resampling + " to " + std::to_string(grid.width) + "x" +
                   std::to_string(grid.height);
    std::string fingerprint = fp->text;
    fingerprint += "imagery v" + std::to_string(kImageryFormatVersion) + "; " + description + "\n";
    fingerprint += "dem " + info.crsWkt + "\n";
    for (double g : grid.gt) fingerprint += CPLSPrintf("%.17g ", g);
    fingerprint += "\n";

    ImagerySourceInfo source;
    source.file = file;
    source.overlaps = true;
    source.width = grid.width;
    source.height = grid.height;
    source.geoTransform = grid.gt;
    source.description = description;

    std::optional<fs::path> cachePath;
    if (options.useCache && !info.cachePath.empty()) {
        std::uint64_t h = fnv1a64(fp->canonicalPaths.front() + "\n");
        h = fnv1a64(fs::path(info.cachePath).filename().string() + "\n" + joinBands(options.bands) +
                        CPLSPrintf(" %g %g", options.stretchLowPercent, options.stretchHighPercent),
                    h);
        char name[40];
        std::snprintf(name, sizeof name, "%016llx.timagery", static_cast<unsigned long long>(h));
        cachePath = fs::path(info.cachePath).parent_path() / name;
    }
    auto pixels = std::make_unique<Pixels>();
    if (cachePath && mapCache(*cachePath, fingerprint, grid, *pixels)) {
        source.cachePath = cachePath->string();
        source.cacheHit = true;
    } else {
        std::vector<std::uint8_t> rgba;
        std::uint64_t covered = 0;
        SourcePlan plan;
        plan.bands = bands.value();
        plan.expand = expand;
        plan.colourBands = colourBands;
        plan.srcWkt = srcWkt;
        plan.grid = grid;
        plan.extent = e;
        if (auto ok =
                warpToRgba(ds, file, plan, info.crsWkt, options, rgba, covered, source.description);
            !ok)
            return ok;
        if (covered == 0) return skipNoOverlap();
        if (cachePath && options.cacheWritable) {
            std::string why;
            if (writeCache(*cachePath, fingerprint, grid, rgba, *pixels, why))
                source.cachePath = cachePath->string();
            else
                warn("cannot write imagery cache (" + why + "): keeping it in memory");
        }
        if (!pixels->data) {
            pixels->owned = std::move(rgba);
            pixels->data = pixels->owned.data();
        }
    }
    impl.layers.push_back(imageryLayerFor(grid.width, grid.height, pixels->data, grid.gt,
                                          info.geoTransform, dem.gridFrame(1.0)));
    impl.pixels.push_back(std::move(pixels));
    impl.sources.push_back(std::move(source));
    return success();
}

}  // namespace

Result<Imagery> Imagery::load(const std::vector<std::string>& files, const Dataset& dem,
                              const ImageryOptions& options) {
    using R = Result<Imagery>;
    const auto start = std::chrono::steady_clock::now();
    ensureGdalRegistered();
    Imagery imagery;
    for (const auto& file : files)
        if (auto ok = loadOne(file, dem, options, *imagery._impl); !ok)
            return R::failure(ok.error());
    imagery._impl->prepareSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return R(std::move(imagery));
}

}  // namespace terracast::io
