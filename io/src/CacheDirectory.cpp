#include <terracast/io/CacheDirectory.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <sys/stat.h>
#include <unistd.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

/// The fallback beside the other users of $TMPDIR: ours alone, by name and by owner.
fs::path privateTempCacheDirectory() {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path base = tmp && *tmp ? fs::path(tmp) : fs::path("/tmp");
    return base / ("terracast-cache-" + std::to_string(::geteuid()));
}

bool homeOrXdgSet() {
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const char* home = std::getenv("HOME");
    return (xdg && *xdg) || (home && *home);
}

}  // namespace

fs::path defaultCacheDirectory() {
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        return fs::path(xdg) / "terracast";
    if (const char* home = std::getenv("HOME"); home && *home)
        return fs::path(home) / ".cache" / "terracast";
    return privateTempCacheDirectory();
}

std::optional<CacheDirectory> openCacheDirectory(
    const std::optional<fs::path>& requested, const std::function<void(const std::string&)>& warn) {
    const bool sharedFallback = !requested && !homeOrXdgSet();
    const fs::path dir = requested ? *requested : defaultCacheDirectory();
    auto refuse = [&](const std::string& why) -> std::optional<CacheDirectory> {
        warn("cache directory " + dir.string() + " " + why + ": keeping the data in memory");
        return std::nullopt;
    };
    struct stat st {};
    if (sharedFallback) {
        // In a directory every user writes to: create it ourselves, then insist it
        // is still a directory (not a link someone swapped in) of ours, mode 0700.
        if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
            return refuse(std::string("is not writable (") + std::strerror(errno) + ")");
        if (::lstat(dir.c_str(), &st) != 0)
            return refuse(std::string("is not writable (") + std::strerror(errno) + ")");
        if (S_ISLNK(st.st_mode)) return refuse("is a symbolic link in a shared directory");
        if (S_ISDIR(st.st_mode) && st.st_uid == ::geteuid() && (st.st_mode & 077) != 0)
            ::chmod(dir.c_str(), 0700);  // ours, made by an older terracast: tighten it
        if (::lstat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
            return refuse("is not a directory");
        if (st.st_uid != ::geteuid())
            return refuse("belongs to user " + std::to_string(st.st_uid) + ", not to this user");
        if ((st.st_mode & 077) != 0) return refuse("is open to other users");
    } else {
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) {
            fs::create_directories(dir, ec);
            if (!ec) ::chmod(dir.c_str(), 0700);
        }
        if (ec || ::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
            return refuse("is not writable" + (ec ? " (" + ec.message() + ")" : std::string()));
    }
    if (st.st_uid != ::geteuid() && st.st_uid != 0)
        return refuse("belongs to user " + std::to_string(st.st_uid) +
                      "; a cache directory must be this user's (or root's, read-only)");
    if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0)
        return refuse("is writable by other users; a cache directory must not be");
    if (::access(dir.c_str(), R_OK | X_OK) != 0)
        return refuse(std::string("is not readable (") + std::strerror(errno) + ")");
    CacheDirectory cache;
    cache.path = dir;
    cache.readable = true;
    if (st.st_uid != ::geteuid())
        cache.whyNotWritable = "is not writable (it is root's)";
    else if (::access(dir.c_str(), W_OK | X_OK) != 0)
        cache.whyNotWritable = std::string("is not writable (") + std::strerror(errno) + ")";
    cache.writable = cache.whyNotWritable.empty();
    return cache;
}

}  // namespace terracast::io
