// The one mechanism behind the DEM and imagery caches (MappedCache.h), in-process:
// a written cache maps back bit for bit, its checksums find damage anywhere in the
// body, the size and the header are checked before a byte is used, the whole file
// is reserved before it is filled, and stale temporaries go while live ones stay.

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <catch2/catch.hpp>

#include <TestFiles.h>
#include <io/IoTestSupport.h>
#include <terracast/io/MappedCache.h>

using namespace terracast;
using namespace terracast::io;
using terracast::test::fileBytes;
using terracast::test::TempDir;
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'T', 'E', 'S', 'T', 'C', 'A', 'C', 'H'};

/// A toy format on the mechanism: magic, u64 body bytes, a label; the body at the
/// first page after the header.
std::vector<unsigned char> header(std::uint64_t bodyBytes, const std::string& label,
                                  std::uint64_t tableHash) {
    CacheHeaderWriter w;
    w.putBytes(kMagic, sizeof kMagic);
    w.put(bodyBytes);
    w.putString(label);
    return std::move(w).finish(tableHash);
}

std::uint64_t headerBytes(const std::string& label) { return header(0, label, 0).size(); }

CacheBody bodyFor(std::uint64_t bodyBytes, const std::string& label) {
    return CacheBody::at(headerBytes(label), bodyBytes);
}

/// Writes a cache of `bytes` pseudo-random body bytes; returns the body.
std::vector<unsigned char> writeCache(const fs::path& path, std::uint64_t bytes,
                                      const std::string& label = "toy") {
    auto writer = CacheFileWriter::create(path, bodyFor(bytes, label), "the toy cache");
    INFO((writer ? std::string() : writer.error()));
    REQUIRE(writer);
    std::vector<unsigned char> body(bytes);
    std::mt19937 rng(7);
    for (auto& b : body) b = static_cast<unsigned char>(rng());
    std::memcpy(writer->data() + writer->body().offset, body.data(), body.size());
    const std::uint64_t tableHash = writer->sealBody();
    auto committed = writer->commit(header(bytes, label, tableHash));
    INFO((committed ? std::string() : committed.error()));
    REQUIRE(committed);
    REQUIRE(committed->saved);
    return body;
}

/// The toy format's header check.
Result<MappedFile> mapToy(const fs::path& path, const std::string& label = "toy") {
    return mapCacheFile(
        path, "a toy cache", [&](const CacheFileSource& source) -> Result<CheckedCacheHeader> {
            using H = Result<CheckedCacheHeader>;
            const std::size_t n = std::size_t(headerBytes(label));
            if (source.size() < n) return H::failure("too short");
            auto h = source.read(0, n);
            if (!h) return H::failure(h.error());
            if (!cacheHeaderSumMatches(h.value())) return H::failure("header checksum");
            std::uint64_t bytes = 0;
            CacheHeaderReader r(h->data() + sizeof kMagic, n);
            if (!r.get(bytes)) return H::failure("short header");
            return CheckedCacheHeader{bodyFor(bytes, label), cacheHeaderTableHash(h.value())};
        });
}

void putBytes(const fs::path& path, const std::vector<unsigned char>& bytes) {
    std::ofstream(path, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

bool hasTemp(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
    return false;
}

}  // namespace

TEST_CASE("MappedCache: a written cache maps back bit for bit, page-aligned, read-only",
          "[mappedcache]") {
    TempDir dir;
    const fs::path path = dir.path() / "a.cache";
    for (const std::uint64_t bytes :
         {std::uint64_t(1), std::uint64_t(3) << 20, (std::uint64_t(5) << 20) + 17}) {
        const auto body = writeCache(path, bytes);
        const CacheBody layout = bodyFor(bytes, "toy");
        CHECK(layout.offset % kCacheAlignment == 0);
        CHECK(layout.checksumOffset % kCacheAlignment == 0);
        CHECK(layout.checksumCount == (bytes + (1u << 20) - 1) >> 20);
        CHECK(fs::file_size(path) == layout.fileBytes);
        auto mapped = mapToy(path);
        INFO((mapped ? std::string() : mapped.error()));
        REQUIRE(mapped);
        REQUIRE(std::memcmp(mapped->data() + layout.offset, body.data(), body.size()) == 0);
        struct stat st {};
        REQUIRE(::stat(path.c_str(), &st) == 0);
        CHECK((st.st_mode & 0777) == (0644 & ~processUmask()));
        CHECK_FALSE(hasTemp(dir.path()));
    }
}

TEST_CASE("MappedCache: damage anywhere is found before a byte is used", "[mappedcache]") {
    TempDir dir;
    const fs::path path = dir.path() / "a.cache";
    const std::uint64_t bytes = (std::uint64_t(3) << 20) + 5;
    writeCache(path, bytes);
    const auto good = fileBytes(path);
    const CacheBody layout = bodyFor(bytes, "toy");
    std::mt19937 rng(3);
    SECTION("one flipped bit in the body, the padding's neighbours or the table") {
        for (int trial = 0; trial < 12; ++trial) {
            auto bad = good;
            const std::uint64_t span = layout.fileBytes - layout.offset;
            std::uint64_t at = layout.offset + std::uint64_t(rng()) % span;
            if (at >= layout.offset + bytes && at < layout.checksumOffset)
                at = layout.offset + bytes - 1;  // padding is not checksummed: hit the body
            bad[at] = static_cast<unsigned char>(bad[at] ^ (1u << (rng() % 8)));
            putBytes(path, bad);
            const auto mapped = mapToy(path);
            REQUIRE_FALSE(mapped);
            CHECK_THAT(mapped.error(),
                       Catch::Contains("corrupt (a block checksum does not match)"));
        }
    }
    SECTION("a truncated or padded file") {
        for (const std::size_t size : {good.size() - 1, good.size() + 4096}) {
            auto bad = good;
            bad.resize(size, 0);
            putBytes(path, bad);
            const auto mapped = mapToy(path);
            REQUIRE_FALSE(mapped);
            CHECK_THAT(mapped.error(), Catch::Contains("truncated or padded"));
        }
    }
    SECTION("a header that lies") {
        auto bad = good;
        bad[9] ^= 1;  // the body size
        putBytes(path, bad);
        const auto mapped = mapToy(path);
        REQUIRE_FALSE(mapped);
        CHECK_THAT(mapped.error(), Catch::Contains("header checksum"));
    }
    SECTION("a FIFO or a directory at the path is never opened") {
        fs::remove(path);
        REQUIRE(::mkfifo(path.c_str(), 0644) == 0);
        const auto fifo = mapToy(path);
        REQUIRE_FALSE(fifo);
        CHECK_THAT(fifo.error(), Catch::Contains("not a regular file"));
        fs::remove(path);
        fs::create_directories(path);
        CHECK_FALSE(mapToy(path));
    }
}

TEST_CASE("MappedCache: a writer sweeps stale temporaries and links, never a live writer's",
          "[mappedcache]") {
    TempDir dir;
    const fs::path path = dir.path() / "a.cache";
    auto live = CacheFileWriter::create(path, bodyFor(100, "toy"), "the toy cache");
    REQUIRE(live);
    const fs::path killed = path.string() + ".tmp.otherhost.4242.0123456789abcdef";
    std::ofstream(killed) << "left by a builder killed with -9";
    std::ofstream(dir.path() / "victim") << "secret";
    const fs::path link = path.string() + ".tmp.host.1.fedcba9876543210";
    fs::create_symlink(dir.path() / "victim", link);

    writeCache(path, 1000);
    CHECK_FALSE(fs::exists(killed));
    CHECK_FALSE(fs::exists(fs::symlink_status(link)));
    CHECK(fileBytes(dir.path() / "victim") ==
          std::vector<unsigned char>{'s', 'e', 'c', 'r', 'e', 't'});
    CHECK(fs::exists(live->tempPath()));                 // locked: its writer is alive
    live = Result<CacheFileWriter>::failure("dropped");  // destroyed: its temporary goes
    CHECK_FALSE(hasTemp(dir.path()));
    CHECK(mapToy(path));
}

TEST_CASE("MappedCache: the file is reserved before it is filled: a file size limit fails at once",
          "[mappedcache]") {
    TempDir dir;
    const fs::path path = dir.path() / "a.cache";
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        std::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{1 << 20, 1 << 20};
        ::setrlimit(RLIMIT_FSIZE, &limit);
        auto writer = CacheFileWriter::create(path, bodyFor(8u << 20, "toy"), "the toy cache");
        const bool refused = !writer && writer.error().find("cannot reserve") != std::string::npos;
        ::_exit(refused ? 0 : 1);
    }
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK_FALSE(fs::exists(path));
    CHECK_FALSE(hasTemp(dir.path()));
}
