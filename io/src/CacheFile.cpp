#include <terracast/io/CacheFile.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <terracast/io/SourceFingerprint.h>

namespace terracast::io {

static_assert(sizeof(MinMax) == 8, "MinMax nodes are stored as two float32");
static_assert(sizeof(float) == 4);

namespace {

constexpr std::uint64_t kMaxHeaderBytes = 16u << 20;
/// magic, version, header bytes: enough to know how much header to read.
constexpr std::size_t kPrefixBytes = 16;

std::uint64_t alignUp(std::uint64_t v) {
    return (v + kCacheAlignment - 1) / kCacheAlignment * kCacheAlignment;
}

std::string errnoText() { return std::strerror(errno); }

/// Whether process `pid` may still be writing: it exists and is not a zombie (a
/// writer killed with SIGKILL and not yet reaped by its parent writes no more).
bool processAlive(pid_t pid) {
    if (::kill(pid, 0) != 0) return errno != ESRCH;  // EPERM: alive, someone else's
    char path[64];
    std::snprintf(path, sizeof path, "/proc/%d/stat", int(pid));
    FILE* f = std::fopen(path, "r");
    if (!f) return true;
    char state = 0;
    // "pid (comm) state ...": comm may hold spaces and parentheses; the state
    // follows the last ')'.
    char line[512];
    const std::size_t n = std::fread(line, 1, sizeof line - 1, f);
    std::fclose(f);
    line[n] = 0;
    if (const char* close = std::strrchr(line, ')'); close && close[1] == ' ') state = close[2];
    return state != 'Z' && state != 'X';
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

/// The header bytes of `meta` for `layout` (checksum included, last).
std::vector<unsigned char> encodeHeader(const CacheMetadata& meta, const CacheLayout& layout) {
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
    w.put(layout.fileBytes);
    w.putString(meta.crsWkt);
    w.putString(meta.fingerprint);
    w.putString(meta.heightUnit);
    w.putString(meta.notes);
    w.put(fnv1a64(w.bytes().data(), w.bytes().size()));
    return std::move(w.bytes());
}

/// Size of the header, which only depends on the strings.
std::uint64_t headerBytesFor(const CacheMetadata& meta) {
    CacheLayout probe;
    return encodeHeader(meta, probe).size();
}

}  // namespace

CacheLayout CacheLayout::make(const CacheMetadata& meta) {
    CacheLayout l;
    l.headerBytes = headerBytesFor(meta);
    l.samplesOffset = alignUp(l.headerBytes);
    l.sampleCount = HeightField::tiledSampleCount(meta.width, meta.height);
    l.pyramidOffset = alignUp(l.samplesOffset + l.sampleCount * sizeof(float));
    l.nodeCount = PyramidLayout::make(meta.width, meta.height, meta.pyramidTileLog2).nodeCount;
    l.fileBytes = l.pyramidOffset + l.nodeCount * sizeof(MinMax);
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
    const int fd = ::open(name.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return R::failure(name + ": cannot open: " + errnoText());
    struct FdCloser {
        int fd;
        ~FdCloser() { ::close(fd); }
    } closer{fd};

    struct stat st {};
    if (::fstat(fd, &st) != 0) return R::failure(name + ": cannot stat: " + errnoText());
    const auto actualBytes = std::uint64_t(st.st_size);
    if (actualBytes < kPrefixBytes) return R::failure(name + ": truncated (no header)");

    unsigned char prefix[kPrefixBytes];
    if (::pread(fd, prefix, kPrefixBytes, 0) != ssize_t(kPrefixBytes))
        return R::failure(name + ": cannot read its header: " + errnoText());
    if (std::memcmp(prefix, kCacheMagic, sizeof kCacheMagic) != 0)
        return R::failure(name + ": not a terracast cache (bad magic)");
    std::uint32_t version = 0, headerBytes = 0;
    std::memcpy(&version, prefix + 8, 4);
    std::memcpy(&headerBytes, prefix + 12, 4);
    if (version != kCacheFormatVersion)
        return R::failure(name + ": cache format version " + std::to_string(version) +
                          ", expected " + std::to_string(kCacheFormatVersion));
    if (headerBytes < kPrefixBytes + 8 || headerBytes > kMaxHeaderBytes)
        return R::failure(name + ": corrupt header (size " + std::to_string(headerBytes) + ")");
    if (actualBytes < headerBytes) return R::failure(name + ": truncated inside its header");

    std::vector<unsigned char> header(headerBytes);
    if (::pread(fd, header.data(), headerBytes, 0) != ssize_t(headerBytes))
        return R::failure(name + ": cannot read its header: " + errnoText());
    std::uint64_t storedSum = 0;
    std::memcpy(&storedSum, header.data() + headerBytes - 8, 8);
    if (fnv1a64(header.data(), headerBytes - 8) != storedSum)
        return R::failure(name + ": header checksum mismatch (corrupt)");

    CacheFile file;
    CacheMetadata& m = file._meta;
    ByteReader r(header.data() + kPrefixBytes, headerBytes - kPrefixBytes);
    std::int32_t width = 0, height = 0, sampleTileLog2 = 0, pyrTileLog2 = 0;
    std::uint32_t hasNodata = 0, reserved = 0;
    double nodata = 0;
    std::uint64_t nodeCount = 0, samplesOffset = 0, pyramidOffset = 0, fileBytes = 0;
    bool ok = r.get(width) && r.get(height) && r.get(sampleTileLog2) && r.get(pyrTileLog2) &&
              r.get(nodeCount);
    for (double& g : m.geoTransform) ok = ok && r.get(g);
    ok = ok && r.get(hasNodata) && r.get(reserved) && r.get(nodata) && r.get(m.validCount) &&
         r.get(m.minHeight) && r.get(m.maxHeight) && r.get(samplesOffset) && r.get(pyramidOffset) &&
         r.get(fileBytes) && r.getString(m.crsWkt) && r.getString(m.fingerprint) &&
         r.getString(m.heightUnit) && r.getString(m.notes);
    if (!ok || r.position() + kPrefixBytes + 8 != headerBytes)
        return R::failure(name + ": corrupt header (fields do not add up)");
    if (width < 2 || height < 2 || width > 65536 || height > 65536 || pyrTileLog2 < 0 ||
        pyrTileLog2 > 12)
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
        l.fileBytes != fileBytes)
        return R::failure(name + ": corrupt header (inconsistent layout)");
    if (actualBytes != fileBytes)
        return R::failure(name + ": truncated or padded (" + std::to_string(actualBytes) +
                          " bytes, header says " + std::to_string(fileBytes) + ")");
    if (m.fingerprint != expectedFingerprint)
        return R::failure(name + ": stale (its sources changed)");

    void* base = ::mmap(nullptr, std::size_t(fileBytes), PROT_READ, MAP_SHARED, fd, 0);
    if (base == MAP_FAILED) return R::failure(name + ": cannot map: " + errnoText());
    file._base = base;
    file._bytes = std::size_t(fileBytes);
    file._path = path;
    file._pyramidLayout = PyramidLayout::make(m.width, m.height, m.pyramidTileLog2);
    return R(std::move(file));
}

CacheFile::CacheFile(CacheFile&& o) noexcept
    : _path(std::move(o._path)),
      _meta(std::move(o._meta)),
      _layout(o._layout),
      _pyramidLayout(std::move(o._pyramidLayout)),
      _base(std::exchange(o._base, nullptr)),
      _bytes(std::exchange(o._bytes, 0)) {}

CacheFile& CacheFile::operator=(CacheFile&& o) noexcept {
    if (this != &o) {
        if (_base) ::munmap(_base, _bytes);
        _path = std::move(o._path);
        _meta = std::move(o._meta);
        _layout = o._layout;
        _pyramidLayout = std::move(o._pyramidLayout);
        _base = std::exchange(o._base, nullptr);
        _bytes = std::exchange(o._bytes, 0);
    }
    return *this;
}

CacheFile::~CacheFile() {
    if (_base) ::munmap(_base, _bytes);
}

HeightField CacheFile::heights() const {
    const auto* bytes = static_cast<const unsigned char*>(_base);
    return HeightField(_meta.width, _meta.height,
                       reinterpret_cast<const float*>(bytes + _layout.samplesOffset));
}

MinMaxPyramid CacheFile::pyramid() const {
    const auto* bytes = static_cast<const unsigned char*>(_base);
    return MinMaxPyramid(_pyramidLayout,
                         reinterpret_cast<const MinMax*>(bytes + _layout.pyramidOffset));
}

// ---- CacheWriter ----------------------------------------------------------------

int removeStaleTemporaries(const std::filesystem::path& path) {
    const std::string prefix = path.filename().string() + ".tmp.";
    std::error_code ec;
    int removed = 0;
    for (const auto& entry : std::filesystem::directory_iterator(path.parent_path(), ec)) {
        const std::string name = entry.path().filename().string();
        if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
        const std::string digits = name.substr(prefix.size());
        if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos)
            continue;
        const auto pid = pid_t(std::stol(digits));
        if (pid <= 0 || pid == ::getpid()) continue;
        if (processAlive(pid)) continue;
        if (::unlink(entry.path().c_str()) == 0) ++removed;
    }
    return removed;
}

Result<CacheWriter> CacheWriter::create(const std::filesystem::path& path,
                                        const CacheMetadata& meta) {
    using R = Result<CacheWriter>;
    CacheWriter w;
    w._path = path;
    w._tempPath = path;
    w._tempPath += ".tmp." + std::to_string(::getpid());
    w._layout = CacheLayout::make(meta);
    const std::string temp = w._tempPath.string();
    removeStaleTemporaries(path);

    w._fd = ::open(temp.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (w._fd < 0) return R::failure(temp + ": cannot create: " + errnoText());
    w._bytes = std::size_t(w._layout.fileBytes);
    // Reserve the blocks now so a full disk fails here, not as SIGBUS while writing.
    if (const int e = ::posix_fallocate(w._fd, 0, off_t(w._bytes)); e != 0) {
        w.discard();
        return R::failure(temp + ": cannot reserve " + std::to_string(w._bytes) +
                          " bytes: " + std::strerror(e));
    }
    void* base = ::mmap(nullptr, w._bytes, PROT_READ | PROT_WRITE, MAP_SHARED, w._fd, 0);
    if (base == MAP_FAILED) {
        const std::string why = errnoText();
        w.discard();
        return R::failure(temp + ": cannot map: " + why);
    }
    w._base = base;
    return R(std::move(w));
}

CacheWriter::CacheWriter(CacheWriter&& o) noexcept
    : _path(std::move(o._path)),
      _tempPath(std::move(o._tempPath)),
      _layout(o._layout),
      _fd(std::exchange(o._fd, -1)),
      _base(std::exchange(o._base, nullptr)),
      _bytes(std::exchange(o._bytes, 0)) {}

CacheWriter& CacheWriter::operator=(CacheWriter&& o) noexcept {
    if (this != &o) {
        discard();
        _path = std::move(o._path);
        _tempPath = std::move(o._tempPath);
        _layout = o._layout;
        _fd = std::exchange(o._fd, -1);
        _base = std::exchange(o._base, nullptr);
        _bytes = std::exchange(o._bytes, 0);
    }
    return *this;
}

CacheWriter::~CacheWriter() { discard(); }

void CacheWriter::discard() {
    if (_base) ::munmap(_base, _bytes);
    _base = nullptr;
    if (_fd >= 0) {
        ::close(_fd);
        ::unlink(_tempPath.c_str());
    }
    _fd = -1;
}

float* CacheWriter::samples() {
    return reinterpret_cast<float*>(static_cast<unsigned char*>(_base) + _layout.samplesOffset);
}

MinMax* CacheWriter::nodes() {
    return reinterpret_cast<MinMax*>(static_cast<unsigned char*>(_base) + _layout.pyramidOffset);
}

Status CacheWriter::commit(const CacheMetadata& meta) {
    const std::string temp = _tempPath.string();
    if (!_base) return Status::failure(temp + ": nothing to commit");
    const CacheLayout check = CacheLayout::make(meta);
    if (check.fileBytes != _layout.fileBytes || check.samplesOffset != _layout.samplesOffset)
        return Status::failure(temp + ": header does not match the file's layout");
    const auto header = encodeHeader(meta, _layout);
    std::memcpy(_base, header.data(), header.size());
    if (::msync(_base, _bytes, MS_SYNC) != 0 || ::fsync(_fd) != 0) {
        const std::string why = errnoText();
        discard();
        return Status::failure(temp + ": cannot write: " + why);
    }
    ::munmap(_base, _bytes);
    _base = nullptr;
    ::close(_fd);
    _fd = -1;
    if (::rename(temp.c_str(), _path.c_str()) != 0) {
        const std::string why = errnoText();
        ::unlink(temp.c_str());
        return Status::failure(_path.string() + ": cannot rename the new cache into place: " + why);
    }
    // Make the rename itself durable.
    const int dir = ::open(_path.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) {
        ::fsync(dir);
        ::close(dir);
    }
    return success();
}

}  // namespace terracast::io
