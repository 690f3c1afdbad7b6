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

#include <terracast/io/InputFile.h>
#include <terracast/io/SourceFingerprint.h>

#include "BlockChecksum.h"
#include "MappedTemp.h"

namespace terracast::io {

static_assert(sizeof(MinMax) == 8, "MinMax nodes are stored as two float32");
static_assert(sizeof(float) == 4);

namespace {

/// magic, version, header bytes: enough to know how much header to read.
constexpr std::size_t kPrefixBytes = 16;

std::uint64_t alignUp(std::uint64_t v) {
    return (v + kCacheAlignment - 1) / kCacheAlignment * kCacheAlignment;
}

/// Appends fixed-width little-endian fields (the host is little-endian: x86-64, arm64).
class ByteWriter {
  public:
    template <typename T>
    void put(T v) {
        const auto at = _bytes.size();
        _bytes.resize(at + sizeof(T));
        std::memcpy(_bytes.data() + at, &v, sizeof(T));
    }
    void putString(const std::string& s) {
        put(std::uint32_t(s.size()));
        _bytes.insert(_bytes.end(), s.begin(), s.end());
    }
    std::vector<unsigned char>& bytes() { return _bytes; }

  private:
    std::vector<unsigned char> _bytes;
};

class ByteReader {
  public:
    ByteReader(const unsigned char* data, std::size_t size) : _data(data), _size(size) {}
    template <typename T>
    bool get(T& v) {
        if (_size - _at < sizeof(T)) return false;
        std::memcpy(&v, _data + _at, sizeof(T));
        _at += sizeof(T);
        return true;
    }
    bool getString(std::string& s) {
        std::uint32_t n = 0;
        if (!get(n) || _size - _at < n) return false;
        s.assign(reinterpret_cast<const char*>(_data + _at), n);
        _at += n;
        return true;
    }
    std::size_t position() const { return _at; }

  private:
    const unsigned char* _data;
    std::size_t _size;
    std::size_t _at = 0;
};

/// The header bytes of `meta` for `layout` (checksums included, last).
std::vector<unsigned char> encodeHeader(const CacheMetadata& meta, const CacheLayout& layout,
                                        std::uint64_t tableHash) {
    ByteWriter w;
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
    w.put(tableHash);
    w.put(detail::hash64(w.bytes().data(), w.bytes().size()));
    return std::move(w.bytes());
}

/// Size of the header, which only depends on the strings.
std::uint64_t headerBytesFor(const CacheMetadata& meta) {
    CacheLayout probe;
    return encodeHeader(meta, probe, 0).size();
}

}  // namespace

std::uint64_t cacheHash64(const void* data, std::size_t bytes) {
    return detail::hash64(data, bytes);
}

CacheLayout CacheLayout::make(const CacheMetadata& meta) {
    CacheLayout l;
    l.headerBytes = headerBytesFor(meta);
    l.samplesOffset = alignUp(l.headerBytes);
    l.sampleCount = HeightField::tiledSampleCount(meta.width, meta.height);
    l.pyramidOffset = alignUp(l.samplesOffset + l.sampleCount * sizeof(float));
    l.nodeCount = PyramidLayout::make(meta.width, meta.height, meta.pyramidTileLog2).nodeCount;
    l.checksumOffset = alignUp(l.pyramidOffset + l.nodeCount * sizeof(MinMax));
    l.checksumCount = detail::checksumBlockCount(l.checksumOffset - l.samplesOffset);
    l.fileBytes = l.checksumOffset + l.checksumCount * sizeof(std::uint64_t);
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
    using R = Result<CacheFile>;
    const std::string name = path.string();
    auto opened = openRegularInput(path, "a cache file");
    if (!opened) return R::failure(opened.error());
    const int fd = opened->get();

    struct stat st {};
    if (::fstat(fd, &st) != 0) return R::failure(name + ": cannot stat: " + std::strerror(errno));
    const auto actualBytes = std::uint64_t(st.st_size);
    if (actualBytes < kPrefixBytes) return R::failure(name + ": truncated (no header)");
    if (actualBytes > kMaxCacheBytes)
        return R::failure(name + ": corrupt (" + std::to_string(actualBytes) +
                          " bytes, more than a cache can hold)");

    unsigned char prefix[kPrefixBytes];
    if (::pread(fd, prefix, kPrefixBytes, 0) != ssize_t(kPrefixBytes))
        return R::failure(name + ": cannot read its header: " + std::strerror(errno));
    if (std::memcmp(prefix, kCacheMagic, sizeof kCacheMagic) != 0)
        return R::failure(name + ": not a terracast cache (bad magic)");
    std::uint32_t version = 0, headerBytes = 0;
    std::memcpy(&version, prefix + 8, 4);
    std::memcpy(&headerBytes, prefix + 12, 4);
    if (version != kCacheFormatVersion)
        return R::failure(name + ": cache format version " + std::to_string(version) +
                          ", expected " + std::to_string(kCacheFormatVersion));
    if (headerBytes < kPrefixBytes + 16 || headerBytes > kMaxCacheHeaderBytes)
        return R::failure(name + ": corrupt header (size " + std::to_string(headerBytes) + ")");
    if (actualBytes < headerBytes) return R::failure(name + ": truncated inside its header");

    std::vector<unsigned char> header(headerBytes);
    if (::pread(fd, header.data(), headerBytes, 0) != ssize_t(headerBytes))
        return R::failure(name + ": cannot read its header: " + std::strerror(errno));
    std::uint64_t storedSum = 0, tableHash = 0;
    std::memcpy(&storedSum, header.data() + headerBytes - 8, 8);
    std::memcpy(&tableHash, header.data() + headerBytes - 16, 8);
    if (detail::hash64(header.data(), headerBytes - 8) != storedSum)
        return R::failure(name + ": header checksum mismatch (corrupt)");

    CacheFile file;
    CacheMetadata& m = file._meta;
    ByteReader r(header.data() + kPrefixBytes, headerBytes - kPrefixBytes);
    std::int32_t width = 0, height = 0, sampleTileLog2 = 0, pyrTileLog2 = 0;
    std::uint32_t hasNodata = 0, reserved = 0;
    double nodata = 0;
    std::uint64_t nodeCount = 0, samplesOffset = 0, pyramidOffset = 0, checksumOffset = 0,
                  blockBytes = 0, fileBytes = 0;
    bool ok = r.get(width) && r.get(height) && r.get(sampleTileLog2) && r.get(pyrTileLog2) &&
              r.get(nodeCount);
    for (double& g : m.geoTransform) ok = ok && r.get(g);
    ok = ok && r.get(hasNodata) && r.get(reserved) && r.get(nodata) && r.get(m.validCount) &&
         r.get(m.minHeight) && r.get(m.maxHeight) && r.get(samplesOffset) && r.get(pyramidOffset) &&
         r.get(checksumOffset) && r.get(blockBytes) && r.get(fileBytes) && r.getString(m.crsWkt) &&
         r.getString(m.fingerprint) && r.getString(m.heightUnit) && r.getString(m.notes);
    if (!ok || r.position() + kPrefixBytes + 16 != headerBytes)
        return R::failure(name + ": corrupt header (fields do not add up)");
    if (!checkGridSize(name, width, height) || pyrTileLog2 < 0 || pyrTileLog2 > 12)
        return R::failure(name + ": corrupt header (grid " + std::to_string(width) + "x" +
                          std::to_string(height) + ")");
    if (sampleTileLog2 != HeightField::kTileLog2 || pyrTileLog2 != pyramidTileLog2)
        return R::failure(name + ": stale (built for other tile sizes)");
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
        return R::failure(name + ": corrupt header (inconsistent layout)");
    if (actualBytes != fileBytes)
        return R::failure(name + ": truncated or padded (" + std::to_string(actualBytes) +
                          " bytes, header says " + std::to_string(fileBytes) + ")");
    if (m.fingerprint != expectedFingerprint)
        return R::failure(name + ": stale (its sources changed)");

    auto mapping = MappedFile::map(fd, path, std::size_t(fileBytes), MappedFile::Access::ReadOnly);
    if (!mapping) return R::failure(mapping.error());
    // The body's checksums, before any sample is used: random bytes anywhere in it
    // (or a file that shrank meanwhile: the mapping then reads zeros) are found here.
    const unsigned char* base = mapping->data();
    const auto* table = reinterpret_cast<const std::uint64_t*>(base + l.checksumOffset);
    if (detail::hash64(table, l.checksumCount * sizeof(std::uint64_t)) != tableHash ||
        !detail::blocksMatch(base + l.samplesOffset, l.checksumOffset - l.samplesOffset, table) ||
        mapping->faulted())
        return R::failure(name + ": corrupt (a block checksum does not match)");
    file._mapping = std::move(mapping).value();
    file._path = path;
    file._pyramidLayout = PyramidLayout::make(m.width, m.height, m.pyramidTileLog2);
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

CacheWriter::CacheWriter() = default;
CacheWriter::CacheWriter(CacheWriter&&) noexcept = default;
CacheWriter& CacheWriter::operator=(CacheWriter&&) noexcept = default;
CacheWriter::~CacheWriter() = default;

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
    removeStaleTemporaries(path);
    auto temp = detail::MappedTemp::create(path, w._layout.fileBytes, "the cache");
    if (!temp) return R::failure(temp.error());
    w._temp = std::make_unique<detail::MappedTemp>(std::move(temp).value());
    w._tempPath = w._temp->tempPath();
    return R(std::move(w));
}

float* CacheWriter::samples() {
    return reinterpret_cast<float*>(_temp->data() + _layout.samplesOffset);
}

MinMax* CacheWriter::nodes() {
    return reinterpret_cast<MinMax*>(_temp->data() + _layout.pyramidOffset);
}

Status CacheWriter::checkIntact() const {
    return _temp ? _temp->checkIntact() : Status::failure(_tempPath.string() + ": not open");
}

Result<CacheFile> CacheWriter::commit(const CacheMetadata& meta) {
    using R = Result<CacheFile>;
    const std::string temp = _tempPath.string();
    if (!_temp) return R::failure(temp + ": nothing to commit");
    const CacheLayout check = CacheLayout::make(meta);
    if (check.fileBytes != _layout.fileBytes || check.samplesOffset != _layout.samplesOffset)
        return R::failure(temp + ": header does not match the file's layout");
    unsigned char* base = _temp->data();
    const auto sums = detail::blockChecksums(base + _layout.samplesOffset,
                                             _layout.checksumOffset - _layout.samplesOffset);
    std::memcpy(base + _layout.checksumOffset, sums.data(), sums.size() * sizeof(std::uint64_t));
    const auto header = encodeHeader(
        meta, _layout, detail::hash64(sums.data(), sums.size() * sizeof(std::uint64_t)));
    std::memcpy(base, header.data(), header.size());
    auto committed = _temp->commit();
    _temp.reset();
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
