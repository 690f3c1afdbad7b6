#pragma once
// Helpers of the hostile-input tests (TestHostileInputs.cpp, TestHostileFilesystem.cpp):
// time-bounded runs of the real binary, and what a clean failure or success looks like.

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "CliSupport.h"
#include "TestFiles.h"

namespace terracast::test {

/// Every run is killed after this long: a hang is a failure (exit 124 or 137).
inline constexpr int kTimeLimitSeconds = 120;

/// `terracast ARGS` under `timeout`, with `environment` before it and `wrapper`
/// (e.g. "bash -c 'ulimit -f 20; exec \"$0\" \"$@\"'") around it.
inline CommandResult runBounded(const std::string& args, const std::string& environment = "",
                                const std::string& wrapper = "", int seconds = kTimeLimitSeconds) {
    return runTerracast(args,
                        environment + " timeout -k 5 " + std::to_string(seconds) + " " + wrapper);
}

/// Runs `bash SCRIPT` under `timeout` (and `wrapper`, e.g. "unshare -m"), stdout and
/// stderr together.
inline CommandResult runScript(const std::string& script, const std::string& wrapper = "") {
    CommandResult r;
    const std::string cmd = "timeout -k 5 " + std::to_string(kTimeLimitSeconds) + " " + wrapper +
                            " bash " + quote(script) + " 2>&1";
    FILE* pipe = popen(cmd.c_str(), "r");
    REQUIRE(pipe);
    char buf[4096];
    while (std::fgets(buf, sizeof buf, pipe)) r.output += buf;
    const int status = pclose(pipe);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return r;
}

/// `wrapper` that runs the command under a shell limit, e.g. ulimit("-f 20").
inline std::string ulimit(const std::string& limit) {
    return "bash -c 'ulimit " + limit + "; exec \"$0\" \"$@\"'";
}

inline int countOf(const std::string& text, const std::string& needle) {
    int n = 0;
    for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
    return n;
}

/// Whether anything named `*.tmp.*` is in `dir` or below it (files, links, directories).
inline bool hasTempFiles(const std::filesystem::path& dir) {
    std::error_code ec;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir, ec))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
    return false;
}

/// Exit 1, exactly one error line that mentions `needle`, nothing at `output` and no
/// temporary files beside it or in the cache.
inline void requireCleanFailure(const CommandResult& r, const std::string& needle,
                                const std::filesystem::path& output,
                                const std::filesystem::path& cacheDir) {
    INFO(r.output);
    REQUIRE(r.exitCode == 1);
    REQUIRE(countOf(r.output, "terracast: error:") == 1);
    REQUIRE(r.output.find(needle) != std::string::npos);
    REQUIRE_FALSE(std::filesystem::exists(output));
    CHECK_FALSE(hasTempFiles(output.parent_path()));
    CHECK_FALSE(hasTempFiles(cacheDir));
}

/// The command succeeded and wrote `output`.
inline void requireRendered(const CommandResult& r, const std::filesystem::path& output) {
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(countOf(r.output, "terracast: error:") == 0);
    REQUIRE(std::filesystem::exists(output));
    CHECK_FALSE(hasTempFiles(output.parent_path()));
}

/// A smooth hill of `w` x `h` samples, metres, `base` at the rim.
inline std::vector<float> hill(int w = 64, int h = 48, double base = 500.0) {
    std::vector<float> v(std::size_t(w) * std::size_t(h));
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const double x = (i - w / 2.0) / w, y = (j - h / 2.0) / h;
            v[std::size_t(j) * std::size_t(w) + std::size_t(i)] =
                float(base + 800.0 * std::exp(-8.0 * (x * x + y * y)));
        }
    return v;
}

inline void writeBytes(const std::string& path, const std::vector<unsigned char>& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

/// A classic little-endian TIFF whose header declares `width` x `height` Float32
/// pixels in one strip, with only 16 bytes of data behind it.
inline std::vector<unsigned char> tinyTiffClaiming(std::uint32_t width, std::uint32_t height) {
    std::vector<unsigned char> b = {'I', 'I', 42, 0, 8, 0, 0, 0};
    auto put16 = [&](std::uint16_t v) {
        b.push_back(std::uint8_t(v & 0xff));
        b.push_back(std::uint8_t(v >> 8));
    };
    auto put32 = [&](std::uint32_t v) {
        for (int k = 0; k < 4; ++k) b.push_back(std::uint8_t(v >> (8 * k)));
    };
    struct Entry {
        std::uint16_t tag, type;
        std::uint32_t value;
    };
    constexpr std::uint16_t kShort = 3, kLong = 4;
    const std::uint32_t dataAt = 8 + 2 + 10 * 12 + 4;
    const Entry entries[] = {{256, kLong, width}, {257, kLong, height}, {258, kShort, 32},
                             {259, kShort, 1},    {262, kShort, 1},     {273, kLong, dataAt},
                             {277, kShort, 1},    {278, kLong, height}, {279, kLong, 16},
                             {339, kShort, 3}};
    put16(10);
    for (const Entry& e : entries) {
        put16(e.tag);
        put16(e.type);
        put32(1);
        if (e.type == kShort) {
            put16(std::uint16_t(e.value));
            put16(0);
        } else {
            put32(e.value);
        }
    }
    put32(0);
    b.resize(b.size() + 16, 0);
    return b;
}

inline bool runningAsRoot() { return ::geteuid() == 0; }

/// Runs the command as user nobody when we are root (root reads and writes
/// anything, so permission cases need an ordinary user), else as ourselves.
inline std::string unprivileged() {
    return runningAsRoot() ? "setpriv --reuid=65534 --regid=65534 --clear-groups" : "";
}

inline void openUp(const std::filesystem::path& p) {
    std::filesystem::permissions(p, std::filesystem::perms::all,
                                 std::filesystem::perm_options::replace);
}

/// Starts `terracast ARGS...` with stdout and stderr into `log`; returns its pid.
inline pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        const std::string bin = terracastBinary();
        std::vector<char*> argv{const_cast<char*>(bin.c_str())};
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        ::execv(bin.c_str(), argv.data());
        ::_exit(127);
    }
    return pid;
}

/// Waits for `pid` (killing it after `seconds`); its wait status.
inline int waitFor(pid_t pid, int seconds = kTimeLimitSeconds) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    int status = 0;
    while (::waitpid(pid, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() > deadline) {
            ::kill(pid, SIGKILL);
            ::waitpid(pid, &status, 0);
            FAIL("the command hung and was killed");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return status;
}

/// Polls until `ready()` or `seconds` pass; whether it became ready.
template <typename F>
inline bool pollFor(F ready, int seconds = 60) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (std::chrono::steady_clock::now() < deadline) {
        if (ready()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
}

}  // namespace terracast::test
