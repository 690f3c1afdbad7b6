#pragma once
// Temporary files and private directories that an interrupted command must not
// leave behind. SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE and SIGXCPU remove every
// registered temporary, then end the process with the same signal (so the shell
// still sees 130, 143, ...). While a CommitGuard lives (the renames of an output
// set), such a signal waits for it: a set is never left half renamed.

#include <filesystem>

namespace terracast::io {

/// One registered temporary: a file, or a private directory removed with what is
/// in it. Registration copies the path into a fixed table that the signal handler
/// reads without locks or allocation; when the table is full the temporary is not
/// registered (it is then only removed by its owner). Destruction unregisters and
/// removes nothing: the owner removes or renames the file first. Move-only.
class TempRegistration {
  public:
    enum class Kind { File, Directory };
    TempRegistration() = default;
    TempRegistration(const std::filesystem::path& path, Kind kind);
    TempRegistration(TempRegistration&& other) noexcept;
    TempRegistration& operator=(TempRegistration&& other) noexcept;
    ~TempRegistration();
    void release();

  private:
    int _slot = -1;
};

/// Installs the handlers for SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE and SIGXCPU
/// (a signal that is ignored, e.g. SIGHUP under nohup, stays ignored). Call once,
/// early in main.
void installSignalCleanup();

/// Holds those signals back while it lives (any thread may take one); the last
/// guard to go delivers what arrived meanwhile. Not copyable.
class CommitGuard {
  public:
    CommitGuard();
    ~CommitGuard();
    CommitGuard(const CommitGuard&) = delete;
    CommitGuard& operator=(const CommitGuard&) = delete;
};

/// What the handlers do before re-raising: removes every registered temporary.
/// Async-signal-safe.
void removeRegisteredTemporaries();

}  // namespace terracast::io
