#include "ImageryCache.h"

#include <cstdio>

namespace terracast::io::detail {

namespace fs = std::filesystem;

namespace {

constexpr char kImageryMagic[8] = {'T', 'R', 'C', 'I', 'M', 'A', 'G', 'E'};

std::uint32_t headerBytesFor(const ImageryCacheKey& key) {
    return std::uint32_t(8 + 4 + 4 + 8 + 48 + 8 + 8 + 8 + 4 + key.fingerprint.size() + 16);
}

CacheBody bodyFor(const ImageryCacheKey& key) {
    return CacheBody::at(headerBytesFor(key),
                         4ull * std::uint64_t(key.width) * std::uint64_t(key.height));
}

std::vector<unsigned char> encodeHeader(const ImageryCacheKey& key, std::uint64_t tableHash) {
    const std::uint32_t headerBytes = headerBytesFor(key);
    const CacheBody body = bodyFor(key);
    CacheHeaderWriter w;
    w.putBytes(kImageryMagic, sizeof kImageryMagic);
    w.put(kImageryFormatVersion);
    w.put(headerBytes);
    w.put(std::int32_t(key.width));
    w.put(std::int32_t(key.height));
    for (double g : key.geoTransform) w.put(g);
    w.put(body.offset);
    w.put(body.checksumOffset);
    w.put(body.fileBytes);
    w.putString(key.fingerprint);
    return std::move(w).finish(tableHash);
}

}  // namespace

fs::path imageryCachePath(const std::string& canonicalSource, const std::string& demCachePath,
                          const std::vector<int>& bands, double stretchLowPercent,
                          double stretchHighPercent) {
    std::string bandList;
    for (int b : bands) {
        if (!bandList.empty()) bandList += ',';
        bandList += std::to_string(b);
    }
    char stretch[64];
    std::snprintf(stretch, sizeof stretch, " %g %g", stretchLowPercent, stretchHighPercent);
    std::uint64_t h = fnv1a64(canonicalSource + "\n");
    h = fnv1a64(fs::path(demCachePath).filename().string() + "\n" + bandList + stretch, h);
    char name[40];
    std::snprintf(name, sizeof name, "%016llx.timagery", static_cast<unsigned long long>(h));
    return fs::path(demCachePath).parent_path() / name;
}

std::optional<MappedImagery> mapImageryCache(const fs::path& path, const ImageryCacheKey& key) {
    const CacheBody body = bodyFor(key);
    auto mapping = mapCacheFile(
        path, "an imagery cache", [&](const CacheFileSource& source) -> Result<CheckedCacheHeader> {
            using H = Result<CheckedCacheHeader>;
            if (auto ok = source.requireSize(body.fileBytes); !ok) return H::failure(ok.error());
            auto header = source.read(0, headerBytesFor(key));
            if (!header) return H::failure(header.error());
            const std::uint64_t tableHash = cacheHeaderTableHash(header.value());
            if (header.value() != encodeHeader(key, tableHash))
                return H::failure(path.string() + ": stale or corrupt header");
            return CheckedCacheHeader{body, tableHash};
        });
    if (!mapping) return std::nullopt;
    MappedImagery m;
    m.mapping = std::move(mapping).value();
    m.pixels = m.mapping.data() + body.offset;
    return m;
}

ImageryCacheWriter::ImageryCacheWriter(CacheFileWriter file, ImageryCacheKey key)
    : _file(std::move(file)), _key(std::move(key)) {}

Result<ImageryCacheWriter> ImageryCacheWriter::create(const fs::path& path,
                                                      const ImageryCacheKey& key) {
    auto file = CacheFileWriter::create(path, bodyFor(key), "the imagery cache");
    if (!file) return Result<ImageryCacheWriter>::failure(file.error());
    return ImageryCacheWriter(std::move(file).value(), key);
}

std::uint8_t* ImageryCacheWriter::pixels() { return _file.data() + _file.body().offset; }

Result<CacheFileWriter::Committed> ImageryCacheWriter::commit() && {
    const std::uint64_t tableHash = _file.sealBody();
    return _file.commit(encodeHeader(_key, tableHash));
}

const std::uint8_t* ImageryCacheWriter::pixelsOf(const MappedFile& mapping) const {
    return mapping.data() + _file.body().offset;
}

}  // namespace terracast::io::detail
