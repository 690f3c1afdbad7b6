// How io creates, commits, maps and reads files (issue 16), in-process: unique
// temporaries, stale sweeps that respect live writers, all-or-none output sets,
// signal cleanup, text inputs that refuse FIFOs and devices and are capped, mapped
// files that survive a truncation, the shared limits, and fingerprints that see
// sidecars, VRT members and same-size replacements.

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include <catch2/catch.hpp>

#include <TestFiles.h>
#include <io/IoTestSupport.h>
#include <terracast/io/InputFile.h>
#include <terracast/io/Limits.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/OutputSet.h>
#include <terracast/io/SourceFingerprint.h>
#include <terracast/io/StagedFile.h>
#include <terracast/io/TempRegistry.h>
#include <terracast/io/TextFile.h>

using namespace terracast;
using namespace terracast::io;
using terracast::test::fileText;
using terracast::test::TempDir;
namespace fs = std::filesystem;

namespace {

bool hasTemp(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
    return false;
}

}  // namespace

TEST_CASE("StagedFile: two temporaries of one process for one target never share a name") {
    TempDir dir;
    const fs::path target = dir.path() / "out.png";
    // Same pid, same host: only the random part keeps them apart (as it does for two
    // builders that are both pid 1 of their own PID namespace).
    auto a = StagedFile::create(target, StagedFile::Kind::Descriptor, "the image");
    auto b = StagedFile::create(target, StagedFile::Kind::Descriptor, "the image");
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CHECK(a->writePath() != b->writePath());
    CHECK(a->writePath().extension() == ".png");
    const std::string name = a->writePath().filename().string();
    CHECK(name.find("out.tmp.") == 0);
    const std::string pidPart = std::string(".").append(std::to_string(::getpid())).append(".");
    CHECK(name.find(pidPart) != std::string::npos);
    struct stat st {};
    REQUIRE(::stat(a->writePath().c_str(), &st) == 0);
    CHECK((st.st_mode & 0777) == 0600);  // private until finished
    REQUIRE(a->write("abc", 3).ok());
    REQUIRE(a->finish(3).ok());
    REQUIRE(a->commit().ok());
    REQUIRE(::stat(target.c_str(), &st) == 0);
    CHECK((st.st_mode & 0777) == (0666 & ~processUmask()));
    CHECK(fileText(target) == "abc");
    CHECK(fs::exists(b->writePath()));
}

TEST_CASE(
    "StagedFile: a link at the target is replaced and never followed, odd targets are refused") {
    TempDir dir;
    const fs::path victim = dir.path() / "victim";
    std::ofstream(victim) << "secret";
    const fs::path target = dir.path() / "out.kml";
    fs::create_symlink(victim, target);
    REQUIRE(writeTextFile(target, "<kml/>", "the KML file").ok());
    CHECK(fileText(victim) == "secret");
    CHECK_FALSE(fs::is_symlink(fs::symlink_status(target)));
    CHECK(fileText(target) == "<kml/>");

    const fs::path fifo = dir.path() / "pipe.kml";
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    const auto refused = writeTextFile(fifo, "x", "the KML file");
    REQUIRE_FALSE(refused.ok());
    CHECK(refused.error().find("not a regular file") != std::string::npos);
    fs::create_directories(dir.path() / "adir");
    CHECK_FALSE(writeTextFile(dir.path() / "adir", "x", "the KML file").ok());
    const auto missing = writeTextFile(dir.path() / "no" / "x.kml", "x", "the KML file");
    REQUIRE_FALSE(missing.ok());
    CHECK(missing.error().find("does not exist") != std::string::npos);
    CHECK_FALSE(hasTemp(dir.path()));
}

TEST_CASE("StagedFile: the stale sweep keeps locked temporaries and removes the rest") {
    TempDir dir;
    const fs::path target = dir.path() / "x.tcache";
    auto live = StagedFile::create(target, StagedFile::Kind::Descriptor, "the cache", 0644,
                                   /*keepExtension=*/false);
    REQUIRE(live.ok());
    const fs::path dead = target.string() + ".tmp.otherhost.1.0123456789abcdef";
    std::ofstream(dead) << "left by a writer that was killed";
    const fs::path link = target.string() + ".tmp.99999";
    fs::create_symlink(dir.path() / "victim", link);
    std::ofstream(dir.path() / "victim") << "secret";
    // A writer of an older terracast: NAME.tmp.PID, no lock; ours is alive.
    const fs::path oldLive = target.string() + ".tmp." + std::to_string(::getpid());
    std::ofstream(oldLive) << "old format, live";

    CHECK(removeStaleTemporaries(target) == 2);
    CHECK(fs::exists(live->writePath()));
    CHECK_FALSE(fs::exists(dead));
    CHECK_FALSE(fs::exists(fs::symlink_status(link)));
    CHECK(fs::exists(oldLive));
    CHECK(fileText(dir.path() / "victim") == "secret");
}

TEST_CASE("OutputSet: all outputs or none, and the old files stay when one fails") {
    TempDir dir;
    const fs::path a = dir.path() / "view.png", b = dir.path() / "view.kml";
    std::ofstream(a) << "old image";
    std::ofstream(b) << "old kml";
    SECTION("a rename that fails puts back what was already replaced") {
        OutputSet outputs;
        REQUIRE(stageTextFile(outputs, a, "new image", "the image").ok());
        REQUIRE(stageTextFile(outputs, b, "new kml", "the KML file").ok());
        // Something takes b's place between writing and committing.
        fs::remove(b);
        fs::create_directories(b / "inside");
        REQUIRE_FALSE(outputs.commit().ok());
        CHECK(fileText(a) == "old image");
        CHECK(fs::is_directory(b));
        CHECK_FALSE(hasTemp(dir.path()));
    }
    SECTION("a set dropped before its commit changes nothing") {
        {
            OutputSet outputs;
            REQUIRE(stageTextFile(outputs, a, "new image", "the image").ok());
            REQUIRE(stageTextFile(outputs, b, "new kml", "the KML file").ok());
        }
        CHECK(fileText(a) == "old image");
        CHECK(fileText(b) == "old kml");
        CHECK_FALSE(hasTemp(dir.path()));
    }
    SECTION("a committed set replaces them all") {
        OutputSet outputs;
        REQUIRE(stageTextFile(outputs, a, "new image", "the image").ok());
        REQUIRE(stageTextFile(outputs, b, "new kml", "the KML file").ok());
        REQUIRE(outputs.commit().ok());
        CHECK(fileText(a) == "new image");
        CHECK(fileText(b) == "new kml");
        CHECK_FALSE(hasTemp(dir.path()));
    }
}

TEST_CASE("writeTextFile: past a file size limit it fails, leaving no file and no temporary") {
    TempDir dir;
    const fs::path target = dir.path() / "view.camera.json";
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        std::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{1024, 1024};
        ::setrlimit(RLIMIT_FSIZE, &limit);
        const auto ok = writeTextFile(target, std::string(4096, 'x'), "the camera file");
        ::_exit(!ok.ok() && ok.error().find("File too large") != std::string::npos ? 0 : 1);
    }
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    CHECK_FALSE(fs::exists(target));
    CHECK_FALSE(hasTemp(dir.path()));
}

TEST_CASE("TempRegistry: what a signal would remove is removed, files and directories") {
    TempDir dir;
    const fs::path file = dir.path() / "a.tmp.x";
    const fs::path priv = dir.path() / "b.tmp.dir";
    std::ofstream(file) << "x";
    fs::create_directories(priv);
    std::ofstream(priv / "inside.tif") << "y";
    std::ofstream(priv / "inside.tif.aux.xml") << "z";
    const fs::path kept = dir.path() / "c.tmp.released";
    std::ofstream(kept) << "x";
    TempRegistration r1(file, TempRegistration::Kind::File);
    TempRegistration r2(priv, TempRegistration::Kind::Directory);
    { TempRegistration r3(kept, TempRegistration::Kind::File); }  // released: its owner renamed it
    removeRegisteredTemporaries();
    CHECK_FALSE(fs::exists(file));
    CHECK_FALSE(fs::exists(priv));
    CHECK(fs::exists(kept));
}

TEST_CASE("readTextInput: FIFOs and devices are refused at once, and the size is capped") {
    TempDir dir;
    const fs::path fifo = dir.path() / "pipe";
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    const auto start = std::chrono::steady_clock::now();
    const auto fromFifo = readTextInput(fifo, "a camera path file");
    REQUIRE_FALSE(fromFifo.ok());
    CHECK(fromFifo.error() == fifo.string() + ": is not a regular file (a pipe, socket or device)");
    const auto fromZero = readTextInput("/dev/zero", "a colour ramp");
    REQUIRE_FALSE(fromZero.ok());
    CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(2));
    const auto fromDir = readTextInput(dir.path(), "a colour ramp");
    REQUIRE_FALSE(fromDir.ok());
    CHECK(fromDir.error().find("is a directory, not a colour ramp") != std::string::npos);
    CHECK(readTextInput(dir.path() / "none", "a colour ramp").error().find("no such file") !=
          std::string::npos);

    const fs::path text = dir.path() / "ramp.txt";
    std::ofstream(text) << std::string(100, 'a');
    const auto atLimit = readTextInput(text, "a colour ramp", 100);
    REQUIRE(atLimit.ok());
    CHECK(atLimit.value().size() == 100);
    std::ofstream(text, std::ios::app) << "b";
    const auto past = readTextInput(text, "a colour ramp", 100);
    REQUIRE_FALSE(past.ok());
    CHECK(past.error().find("over the 100-byte limit for a colour ramp") != std::string::npos);
}

TEST_CASE("MappedFile: a file truncated under its mapping is reported, never a SIGBUS") {
    TempDir dir;
    const fs::path path = dir.path() / "x.tcache";
    const std::size_t bytes = 1 << 20;
    std::ofstream(path, std::ios::binary) << std::string(bytes, 'c');
    const UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    REQUIRE(fd);
    auto mapped = MappedFile::map(fd.get(), path, bytes, MappedFile::Access::ReadOnly);
    REQUIRE(mapped.ok());
    CHECK(mapped->checkIntact().ok());
    CHECK(checkMappedFiles().ok());
    // Readers hold a shared lock: a cooperating writer's exclusive lock waits.
    const UniqueFd other(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    CHECK(::flock(other.get(), LOCK_EX | LOCK_NB) != 0);

    fs::resize_file(path, 4096);  // someone else truncates it
    const volatile unsigned char* data = mapped->data();
    unsigned sum = 0;
    for (std::size_t k = 0; k < bytes; k += 4096) sum += data[k];  // past the end
    CHECK(mapped->faulted());
    const auto status = mapped->checkIntact();
    REQUIRE_FALSE(status.ok());
    CHECK(status.error().find("the cache changed while in use") != std::string::npos);
    CHECK_FALSE(checkMappedFiles().ok());
    (void)sum;
    mapped = MappedFile();
    CHECK(checkMappedFiles().ok());
}

TEST_CASE("MappedFile: a rewrite in place of the same size is reported") {
    TempDir dir;
    const fs::path path = dir.path() / "x.tcache";
    std::ofstream(path, std::ios::binary) << std::string(8192, 'c');
    const UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    auto mapped = MappedFile::map(fd.get(), path, 8192, MappedFile::Access::ReadOnly);
    REQUIRE(mapped.ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // past the clock's tick
    {
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(100);
        f.put('d');
    }
    CHECK_FALSE(mapped->faulted());
    CHECK_FALSE(mapped->checkIntact().ok());
}

TEST_CASE(
    "MappedFile: a rename over the mapped file leaves it intact, a rewrite before it does not") {
    TempDir dir;
    const fs::path path = dir.path() / "x.tcache";
    for (const bool rewrittenFirst : {false, true}) {
        std::ofstream(path, std::ios::binary | std::ios::trunc) << std::string(8192, 'c');
        const UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
        auto mapped = MappedFile::map(fd.get(), path, 8192, MappedFile::Access::ReadOnly);
        REQUIRE(mapped.ok());
        std::this_thread::sleep_for(std::chrono::milliseconds(30));  // past the clock's tick
        if (rewrittenFirst) {
            std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
            f.seekp(100);
            f.put('d');
        }
        // Another builder's cache replaces it (terracast never writes into a cache).
        const fs::path other = dir.path() / "x.tcache.tmp.other";
        std::ofstream(other, std::ios::binary) << std::string(8192, 'e');
        fs::rename(other, path);
        INFO("rewritten first: " << rewrittenFirst);
        CHECK(mapped->checkIntact().ok() == !rewrittenFirst);
        CHECK(mapped->data()[0] == 'c');
    }
}

TEST_CASE("Limits: grids are checked at the limit and one past it") {
    CHECK(checkGridSize("g", kMaxGridSide, 2).ok());
    CHECK_FALSE(checkGridSize("g", kMaxGridSide + 1, 2).ok());
    CHECK(checkGridSize("g", 65536, 65536).ok());
    CHECK_FALSE(checkGridSize("g", 65536, 65537).ok());
    CHECK(checkGridSize("g", 70000, 40).ok());
    CHECK_FALSE(checkGridSize("g", 1, 300).ok());
    CHECK(checkGridSize("g", 65536, 65537).error().find("too large") != std::string::npos);
}

TEST_CASE("SourceFingerprint: sidecars, VRT members and same-size replacements all count") {
    TempDir dir;
    const std::string tif = dir.file("a.tif");
    const double gt[6] = {500000, 30, 0, 5000000, 0, -30};
    std::vector<float> v(64 * 48, 100.0f);
    terracast::test::writeGeoTiff(tif, 64, 48, v, 32632, gt);
    const std::string vrt = dir.file("m.vrt");
    std::ofstream(vrt) << "<VRTDataset rasterXSize=\"64\" rasterYSize=\"48\"><VRTRasterBand "
                          "dataType=\"Float32\" band=\"1\"><SimpleSource><SourceFilename "
                          "relativeToVRT=\"1\">a.tif</SourceFilename><SourceBand>1</SourceBand>"
                          "</SimpleSource></VRTRasterBand></VRTDataset>\n";
    auto fingerprint = [&] {
        auto fp = fingerprintSources({vrt});
        REQUIRE(fp.ok());
        return fp.value().text;
    };
    const std::string first = fingerprint();
    CHECK(first.find(fs::canonical(tif).string()) != std::string::npos);
    CHECK(first == fingerprint());
    // A sidecar appears beside the member.
    std::ofstream(tif + ".aux.xml") << "<PAMDataset/>\n";
    const std::string withAux = fingerprint();
    CHECK(withAux != first);
    CHECK(withAux.find("a.tif.aux.xml") != std::string::npos);
    // The member rewritten with the same size and its mtime restored.
    const auto when = fs::last_write_time(tif);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    v[5] = 200.0f;
    terracast::test::writeGeoTiff(tif, 64, 48, v, 32632, gt);
    fs::last_write_time(tif, when);
    CHECK(fingerprint() != withAux);
    // A member that is a FIFO is refused before GDAL could open it.
    fs::remove(tif);
    REQUIRE(::mkfifo(tif.c_str(), 0644) == 0);
    const auto fifo = fingerprintSources({vrt});
    REQUIRE_FALSE(fifo.ok());
    CHECK(fifo.error().find("is not a regular file") != std::string::npos);
    CHECK(fifo.error().find("m.vrt") != std::string::npos);
}
