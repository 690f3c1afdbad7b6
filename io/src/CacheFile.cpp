#include <terracast/io/CacheFile.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "BlockChecksum.h"

namespace terracast::io {

static_assert(sizeof(MinMax) == 8, "MinMax nodes are stored as two float32");
static_assert(sizeof(float) == 4);

namespace {

/// magic, version, header bytes: enough to know how much header to read.
constexpr std::size_t kPrefixBytes = 16;

/// The header bytes of `meta` for `layout` (checksums included, last).
std::vector<unsigned char> encodeHeader(const CacheMetadata& meta, const CacheLayout& layout,
                                        std::uint64_t tableHash) {
    CacheHeaderWriter w;
    for (char c : kCacheMagic) w.put(c);
    w.put(kCacheFormatVersion);
    w.put(std::uint32_t(layout.headerBytes));
    w.put(std::int32_t(meta.width));
    w.put(std::int32_t(meta.height));
    w.put(std::int32_t(HeightField::kTileLog2));
    w.put(std::int32_t(meta.pyramidTileLog2));
    w.put(layout.nodeCount);
    for (double g : meta.geoTransform) w.put(g);
    w.put(std::uint32_t(meta.nodata.has_value()));
    w.put(std::uint32_t(0));
    w.put(meta.nodata.value_or(0.0));
    w.put(meta.validCount);
    w.put(meta.minHeight);
    w.put(meta.maxHeight);
    w.put(layout.samplesOffset);
    w.put(layout.pyramidOffset);
    w.put(layout.checksumOffset);
    w.put(detail::kChecksumBlockBytes);
    w.put(layout.fileBytes);
    w.putString(meta.crsWkt);
    w.putString(meta.fingerprint);
    w.putString(meta.heightUnit);
    w.putString(meta.notes);
    return std::move(w).finish(tableHash);
}

/// Size of the header, which only depends on the strings.
std::uint64_t headerBytesFor(const CacheMetadata& meta) {
    CacheLayout probe;
    return encodeHeader(meta, probe, 0).size();
}

/// The checksummed part of the file: samples, pyramid and the padding between them.
CacheBody bodyOf(const CacheLayout& l) {
    return CacheBody::at(l.samplesOffset, l.checksumOffset - l.samplesOffset);
}

}  // namespace

CacheLayout CacheLayout::make(const CacheMetadata& meta) {
    CacheLayout l;
    l.headerBytes = headerBytesFor(meta);
    l.samplesOffset = alignToCachePage(l.headerBytes);
    l.sampleCount = HeightField::tiledSampleCount(meta.width, meta.height);
    l.pyramidOffset = alignToCachePage(l.samplesOffset + l.sampleCount * sizeof(float));
    l.nodeCount = PyramidLayout::make(meta.width, meta.height, meta.pyramidTileLog2).nodeCount;
    l.checksumOffset = alignToCachePage(l.pyramidOffset + l.nodeCount * sizeof(MinMax));
    const CacheBody body = bodyOf(l);
    l.checksumCount = body.checksumCount;
    l.fileBytes = body.fileBytes;
    return l;
}

std::filesystem::path cacheFilePath(const std::filesystem::path& cacheDir,
                                    const std::vector<std::string>& canonicalPaths,
                                    int pyramidTileLog2) {
    std::uint64_t h = kFnvOffsetBasis;
    for (const auto& p : canonicalPaths) h = fnv1a64(p + "\n", h);
    h = fnv1a64("tile=" + std::to_string(HeightField::kTileLog2) +
                    " pyramid=" + std::to_string(pyramidTileLog2) +
                    " version=" + std::to_string(kCacheFormatVersion),
                h);
    char name[32];
    std::snprintf(name, sizeof name, "%016llx", static_cast<unsigned long long>(h));
    return cacheDir / (std::string(name) + kCacheExtension);
}

// ---- CacheFile ------------------------------------------------------------------

Result<CacheFile> CacheFile::map(const std::filesystem::path& path,
                                 const std::string& expectedFingerprint, int pyramidTileLog2) {
    return map(path, std::optional<std::string>(expectedFingerprint),
               std::optional<int>(pyramidTileLog2));
}

Result<CacheFile> CacheFile::mapAnySources(const std::filesystem::path& path) {
    return map(path, std::nullopt, std::nullopt);
}

Result<CacheFile> CacheFile::map(const std::filesystem::path& path,
                                 const std::optional<std::string>& expectedFingerprint,
                                 std::optional<int> pyramidTileLog2) {
    using R = Result<CacheFile>;
    const std::string name = path.string();
    CacheFile file;
    auto checkHeader = [&](const CacheFileSource& source) -> Result<CheckedCacheHeader> {
        using H = Result<CheckedCacheHeader>;
        const std::uint64_t actualBytes = source.size();
        if (actualBytes < kPrefixBytes) return H::failure(name + ": truncated (no header)");
        if (actualBytes > kMaxCacheBytes)
            return H::failure(name + ": corrupt (" + std::to_string(actualBytes) +
                              " bytes, more than a cache can hold)");
        auto prefix = source.read(0, kPrefixBytes);
        if (!prefix) return H::failure(prefix.error());
        if (std::memcmp(prefix->data(), kCacheMagic, sizeof kCacheMagic) != 0)
            return H::failure(name + ": not a terracast cache (bad magic)");
        std::uint32_t version = 0, headerBytes = 0;
        std::memcpy(&version, prefix->data() + 8, 4);
        std::memcpy(&headerBytes, prefix->data() + 12, 4);
        if (version != kCacheFormatVersion)
            return H::failure(name + ": cache format version " + std::to_string(version) +
                              ", expected " + std::to_string(kCacheFormatVersion));
        if (headerBytes < kPrefixBytes + 16 || headerBytes > kMaxCacheHeaderBytes)
            return H::failure(name + ": corrupt header (size " + std::to_string(headerBytes) + ")");
        if (actualBytes < headerBytes) return H::failure(name + ": truncated inside its header");

        auto header = source.read(0, headerBytes);
        if (!header) return H::failure(header.error());
        if (!cacheHeaderSumMatches(header.value()))
            return H::failure(name + ": header checksum mismatch (corrupt)");

        CacheMetadata& m = file._meta;
        CacheHeaderReader r(header->data() + kPrefixBytes, headerBytes - kPrefixBytes);
        std::int32_t width = 0, height = 0, sampleTileLog2 = 0, pyrTileLog2 = 0;
        std::uint32_t hasNodata = 0, reserved = 0;
        double nodata = 0;
        std::uint64_t nodeCount = 0, samplesOffset = 0, pyramidOffset = 0, checksumOffset = 0,
                      blockBytes = 0, fileBytes = 0;
        bool ok = r.get(width) && r.get(height) && r.get(sampleTileLog2) && r.get(pyrTileLog2) &&
                  r.get(nodeCount);
        for (double& g : m.geoTransform) ok = ok && r.get(g);
        ok = ok && r.get(hasNodata) && r.get(reserved) && r.get(nodata) && r.get(m.validCount) &&
             r.get(m.minHeight) && r.get(m.maxHeight) && r.get(samplesOffset) &&
             r.get(pyramidOffset) && r.get(checksumOffset) && r.get(blockBytes) &&
             r.get(fileBytes) && r.getString(m.crsWkt) && r.getString(m.fingerprint) &&
             r.getString(m.heightUnit) && r.getString(m.notes);
        if (!ok || r.position() + kPrefixBytes + 16 != headerBytes)
            return H::failure(name + ": corrupt header (fields do not add up)");
        if (!checkGridSize(name, width, height) || pyrTileLog2 < 0 || pyrTileLog2 > 12)
            return H::failure(name + ": corrupt header (grid " + std::to_string(width) + "x" +
                              std::to_string(height) + ")");
        if (sampleTileLog2 != HeightField::kTileLog2 ||
            (pyramidTileLog2 && pyrTileLog2 != *pyramidTileLog2))
            return H::failure(name + ": stale (built for other tile sizes)");
        m.width = width;
        m.height = height;
        m.pyramidTileLog2 = pyrTileLog2;
        if (hasNodata) m.nodata = nodata;

        file._layout = CacheLayout::make(m);
        const CacheLayout& l = file._layout;
        if (l.headerBytes != headerBytes || l.nodeCount != nodeCount ||
            l.samplesOffset != samplesOffset || l.pyramidOffset != pyramidOffset ||
            l.checksumOffset != checksumOffset || blockBytes != detail::kChecksumBlockBytes ||
            l.fileBytes != fileBytes)
            return H::failure(name + ": corrupt header (inconsistent layout)");
        if (auto sized = source.requireSize(fileBytes); !sized) return H::failure(sized.error());
        if (expectedFingerprint && m.fingerprint != *expectedFingerprint)
            return H::failure(name + ": stale (its sources changed)");
        return CheckedCacheHeader{bodyOf(l), cacheHeaderTableHash(header.value())};
    };
    auto mapping = mapCacheFile(path, "a cache file", checkHeader);
    if (!mapping) return R::failure(mapping.error());
    file._mapping = std::move(mapping).value();
    file._path = path;
    file._pyramidLayout =
        PyramidLayout::make(file._meta.width, file._meta.height, file._meta.pyramidTileLog2);
    return R(std::move(file));
}

HeightField CacheFile::heights() const {
    return HeightField(_meta.width, _meta.height,
                       reinterpret_cast<const float*>(_mapping.data() + _layout.samplesOffset));
}

MinMaxPyramid CacheFile::pyramid() const {
    return MinMaxPyramid(_pyramidLayout,
                         reinterpret_cast<const MinMax*>(_mapping.data() + _layout.pyramidOffset));
}

// ---- CacheWriter ----------------------------------------------------------------

Result<CacheWriter> CacheWriter::create(const std::filesystem::path& path,
                                        const CacheMetadata& meta) {
    using R = Result<CacheWriter>;
    if (auto ok = checkGridSize(path.string(), meta.width, meta.height); !ok)
        return R::failure(ok.error());
    CacheWriter w;
    w._path = path;
    w._layout = CacheLayout::make(meta);
    if (w._layout.fileBytes > kMaxCacheBytes || w._layout.headerBytes > kMaxCacheHeaderBytes)
        return R::failure(path.string() + ": a cache of " + std::to_string(w._layout.fileBytes) +
                          " bytes is over the limit");
    auto file = CacheFileWriter::create(path, bodyOf(w._layout), "the cache");
    if (!file) return R::failure(file.error());
    w._file.emplace(std::move(file).value());
    w._tempPath = w._file->tempPath();
    return R(std::move(w));
}

float* CacheWriter::samples() {
    return reinterpret_cast<float*>(_file->data() + _layout.samplesOffset);
}

MinMax* CacheWriter::nodes() {
    return reinterpret_cast<MinMax*>(_file->data() + _layout.pyramidOffset);
}

Status CacheWriter::checkIntact() const {
    return _file ? _file->checkIntact() : Status::failure(_tempPath.string() + ": not open");
}

Result<CacheFile> CacheWriter::commit(const CacheMetadata& meta) {
    using R = Result<CacheFile>;
    const std::string temp = _tempPath.string();
    if (!_file) return R::failure(temp + ": nothing to commit");
    const CacheLayout check = CacheLayout::make(meta);
    if (check.fileBytes != _layout.fileBytes || check.samplesOffset != _layout.samplesOffset)
        return R::failure(temp + ": header does not match the file's layout");
    const std::uint64_t tableHash = _file->sealBody();
    auto committed = _file->commit(encodeHeader(meta, _layout, tableHash));
    _file.reset();
    if (!committed) return R::failure(committed.error());
    CacheFile file;
    file._path = committed->saved ? _path : _tempPath;
    file._unsavedReason = committed->whyNotSaved;
    file._meta = meta;
    file._layout = _layout;
    file._pyramidLayout = PyramidLayout::make(meta.width, meta.height, meta.pyramidTileLog2);
    file._mapping = std::move(committed->mapping);
    return R(std::move(file));
}

}  // namespace terracast::io
