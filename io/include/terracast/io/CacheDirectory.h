#pragma once
// Where caches live, and whether terracast may trust what is there: a cache
// directory is checked as ssh checks ~/.ssh.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

namespace terracast::io {

/// A cache directory and what may be done in it.
struct CacheDirectory {
    std::filesystem::path path;
    /// Caches there may be mapped: the directory (links followed) is owned by this
    /// user or by root, and neither its group nor others may write to it (nobody else
    /// can plant or swap a file in it).
    bool readable = false;
    /// New caches may be written there: readable, owned by this user, writable.
    bool writable = false;
    /// Why it is not writable (empty when it is): for the warning when a cache
    /// would have to be built.
    std::string whyNotWritable;
};

/// The default cache directory: $XDG_CACHE_HOME/terracast, else ~/.cache/terracast,
/// else (neither HOME nor XDG_CACHE_HOME set) `$TMPDIR/terracast-cache-<uid>` (/tmp
/// without TMPDIR), which must then be a real directory (not a link) of this user's
/// with mode 0700: never a directory shared with other users.
std::filesystem::path defaultCacheDirectory();

/// Opens `requested` (else the default), creating it (mode 0700) if needed, and
/// checks its owner and mode. Nullopt, after one `warn`ing that ends in "keeping the
/// data in memory", when caches there can neither be read nor written: it cannot be
/// created, is not a directory, or is someone else's or writable by others.
std::optional<CacheDirectory> openCacheDirectory(
    const std::optional<std::filesystem::path>& requested,
    const std::function<void(const std::string&)>& warn);

}  // namespace terracast::io
