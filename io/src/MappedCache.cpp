#include <terracast/io/MappedCache.h>

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <terracast/io/InputFile.h>
#include <terracast/io/Limits.h>

#include "BlockChecksum.h"

namespace terracast::io {

namespace fs = std::filesystem;

std::uint64_t alignToCachePage(std::uint64_t bytes) {
    return (bytes + kCacheAlignment - 1) / kCacheAlignment * kCacheAlignment;
}

std::uint64_t cacheHash64(const void* data, std::size_t bytes) {
    return detail::hash64(data, bytes);
}

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed) {
    constexpr std::uint64_t kPrime = 0x100000001b3ull;
    const auto* p = static_cast<const unsigned char*>(data);
    std::uint64_t h = seed;
    for (std::size_t k = 0; k < bytes; ++k) {
        h ^= p[k];
        h *= kPrime;
    }
    return h;
}

CacheBody CacheBody::at(std::uint64_t start, std::uint64_t bytes) {
    CacheBody b;
    b.offset = alignToCachePage(start);
    b.bytes = bytes;
    b.checksumOffset = alignToCachePage(b.offset + bytes);
    b.checksumCount = detail::checksumBlockCount(bytes);
    b.fileBytes = b.checksumOffset + b.checksumCount * sizeof(std::uint64_t);
    return b;
}

// ---- headers ----------------------------------------------------------------------

void CacheHeaderWriter::putBytes(const void* data, std::size_t bytes) {
    const std::size_t at = _bytes.size();
    _bytes.resize(at + bytes);
    if (bytes > 0) std::memcpy(_bytes.data() + at, data, bytes);
}

void CacheHeaderWriter::putString(const std::string& s) {
    put(std::uint32_t(s.size()));
    putBytes(s.data(), s.size());
}

std::vector<unsigned char> CacheHeaderWriter::finish(std::uint64_t tableHash) && {
    put(tableHash);
    put(detail::hash64(_bytes.data(), _bytes.size()));
    return std::move(_bytes);
}

bool CacheHeaderReader::getString(std::string& s) {
    std::uint32_t n = 0;
    if (!get(n) || _size - _at < n) return false;
    s.assign(reinterpret_cast<const char*>(_data + _at), n);
    _at += n;
    return true;
}

bool cacheHeaderSumMatches(const std::vector<unsigned char>& header) {
    if (header.size() < 8) return false;
    std::uint64_t stored = 0;
    std::memcpy(&stored, header.data() + header.size() - 8, 8);
    return detail::hash64(header.data(), header.size() - 8) == stored;
}

std::uint64_t cacheHeaderTableHash(const std::vector<unsigned char>& header) {
    std::uint64_t tableHash = 0;
    std::memcpy(&tableHash, header.data() + header.size() - 16, 8);
    return tableHash;
}

// ---- writing ----------------------------------------------------------------------

/// The temporary: a StagedFile of a fixed size, reserved on disk and mapped.
struct CacheFileWriter::Temp {
    std::optional<StagedFile> staged;
    MappedFile mapping;
};

CacheFileWriter::CacheFileWriter() = default;
CacheFileWriter::CacheFileWriter(CacheFileWriter&&) noexcept = default;
CacheFileWriter& CacheFileWriter::operator=(CacheFileWriter&&) noexcept = default;
CacheFileWriter::~CacheFileWriter() = default;

Result<CacheFileWriter> CacheFileWriter::create(const fs::path& target, const CacheBody& body,
                                                const std::string& what) {
    using R = Result<CacheFileWriter>;
    removeStaleTemporaries(target);
    auto staged = StagedFile::create(target, StagedFile::Kind::Descriptor, what, 0644,
                                     /*keepExtension=*/false);
    if (!staged) return R::failure(staged.error());
    CacheFileWriter w;
    w._body = body;
    w._temp = std::make_unique<Temp>();
    Temp& t = *w._temp;
    t.staged.emplace(std::move(staged).value());
    w._tempPath = t.staged->writePath();
    // Reserved up front, so that a full disk fails here and never as a SIGBUS while
    // the mapping is filled.
    if (const int e = ::posix_fallocate(t.staged->fd(), 0, off_t(body.fileBytes)); e != 0)
        return R::failure(w._tempPath.string() + ": cannot reserve " +
                          std::to_string(body.fileBytes) + " bytes: " + std::strerror(e));
    auto mapping = MappedFile::map(t.staged->fd(), w._tempPath, std::size_t(body.fileBytes),
                                   MappedFile::Access::ReadWrite);
    if (!mapping) return R::failure(mapping.error());
    t.mapping = std::move(mapping).value();
    return R(std::move(w));
}

unsigned char* CacheFileWriter::data() { return _temp->mapping.writableData(); }

Status CacheFileWriter::checkIntact() const {
    return _temp ? _temp->mapping.checkIntact()
                 : Status::failure(_tempPath.string() + ": not open");
}

std::uint64_t CacheFileWriter::sealBody() {
    unsigned char* base = data();
    const auto sums = detail::blockChecksums(base + _body.offset, _body.bytes);
    std::memcpy(base + _body.checksumOffset, sums.data(), sums.size() * sizeof(std::uint64_t));
    return detail::hash64(sums.data(), sums.size() * sizeof(std::uint64_t));
}

Result<CacheFileWriter::Committed> CacheFileWriter::commit(
    const std::vector<unsigned char>& header) {
    using R = Result<Committed>;
    const std::string temp = _tempPath.string();
    if (!_temp) return R::failure(temp + ": nothing to commit");
    if (header.size() > _body.offset)
        return R::failure(temp + ": header does not match the file's layout");
    std::unique_ptr<Temp> t = std::move(_temp);
    MappedFile& mapping = t->mapping;
    std::memcpy(mapping.writableData(), header.data(), header.size());
    if (auto ok = mapping.checkIntact(); !ok) return R::failure(ok.error());
    if (::msync(mapping.writableData(), mapping.size(), MS_SYNC) != 0)
        return R::failure(t->staged->failureText(std::strerror(errno)));
    if (auto ok = mapping.checkIntact(); !ok) return R::failure(ok.error());
    if (auto ok = t->staged->finish(mapping.size()); !ok) return R::failure(ok.error());
    Committed c;
    const fs::path target = t->staged->target();
    // StagedFile::commit renames over the target and syncs the directory.
    if (auto ok = t->staged->commit(); ok) {
        c.saved = true;
        if (auto ro = mapping.makeReadOnly(target); !ro) return R::failure(ro.error());
    } else {
        // The temporary is unlinked (commit removed it) but still mapped: the data
        // serve this run.
        c.whyNotSaved = ok.error();
        if (auto ro = mapping.makeReadOnly(temp); !ro) return R::failure(ro.error());
    }
    c.mapping = std::move(mapping);
    return R(std::move(c));
}

// ---- reading ----------------------------------------------------------------------

Result<std::vector<unsigned char>> CacheFileSource::read(std::uint64_t offset,
                                                         std::size_t bytes) const {
    using R = Result<std::vector<unsigned char>>;
    std::vector<unsigned char> out(bytes);
    if (::pread(_fd, out.data(), bytes, off_t(offset)) != ssize_t(bytes))
        return R::failure(_path.string() + ": cannot read its header: " + std::strerror(errno));
    return out;
}

Status CacheFileSource::requireSize(std::uint64_t fileBytes) const {
    if (_size != fileBytes)
        return Status::failure(_path.string() + ": truncated or padded (" + std::to_string(_size) +
                               " bytes, header says " + std::to_string(fileBytes) + ")");
    return success();
}

Result<MappedFile> mapCacheFile(const fs::path& path, const std::string& what,
                                const CacheHeaderCheck& checkHeader) {
    using R = Result<MappedFile>;
    const std::string name = path.string();
    auto opened = openRegularInput(path, what);
    if (!opened) return R::failure(opened.error());
    const int fd = opened->get();
    struct stat st {};
    if (::fstat(fd, &st) != 0) return R::failure(name + ": cannot stat: " + std::strerror(errno));
    const auto size = std::uint64_t(st.st_size);
    const CacheFileSource source(fd, path, size);
    auto header = checkHeader(source);
    if (!header) return R::failure(header.error());
    const CacheBody& body = header->body;
    if (auto ok = source.requireSize(body.fileBytes); !ok) return R::failure(ok.error());
    if (body.fileBytes > kMaxCacheBytes || body.checksumOffset < body.offset + body.bytes ||
        body.checksumCount != detail::checksumBlockCount(body.bytes) ||
        body.fileBytes != body.checksumOffset + body.checksumCount * sizeof(std::uint64_t))
        return R::failure(name + ": corrupt header (inconsistent layout)");

    auto mapping =
        MappedFile::map(fd, path, std::size_t(body.fileBytes), MappedFile::Access::ReadOnly);
    if (!mapping) return R::failure(mapping.error());
    // The body's checksums, before any byte of it is used: random bytes anywhere in
    // it (or a file that shrank meanwhile: the mapping then reads zeros) are found here.
    const unsigned char* base = mapping->data();
    const auto* table = reinterpret_cast<const std::uint64_t*>(base + body.checksumOffset);
    if (detail::hash64(table, body.checksumCount * sizeof(std::uint64_t)) != header->tableHash ||
        !detail::blocksMatch(base + body.offset, body.bytes, table) || mapping->faulted())
        return R::failure(name + ": corrupt (a block checksum does not match)");
    return mapping;
}

}  // namespace terracast::io
