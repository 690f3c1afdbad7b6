#include <terracast/io/TempRegistry.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <utility>

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace terracast::io {

namespace {

constexpr int kSlots = 128;
constexpr std::size_t kPathBytes = 4096;

/// A slot is free (0), being written (1) or live (2, the handler removes it).
struct Slot {
    std::atomic<int> state{0};
    std::atomic<int> kind{0};
    char path[kPathBytes];
};
Slot gSlots[kSlots];

/// Removes the entries of a directory and the directory, with raw system calls
/// (opendir allocates, so it is not async-signal-safe).
void removeDirectory(const char* path) {
    const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd >= 0) {
        alignas(8) char buffer[4096];
        for (;;) {
            const long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
            if (n <= 0) break;
            for (long at = 0; at < n;) {
                // struct linux_dirent64: u64 ino, s64 off, u16 reclen, u8 type, char name[]
                unsigned short reclen = 0;
                std::memcpy(&reclen, buffer + at + 16, sizeof reclen);
                const char* name = buffer + at + 19;
                if (std::strcmp(name, ".") != 0 && std::strcmp(name, "..") != 0)
                    ::unlinkat(fd, name, 0);
                at += reclen;
            }
        }
        ::close(fd);
    }
    ::rmdir(path);
}

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGXCPU};

std::atomic<int> gCommitting{0};     ///< live CommitGuards
std::atomic<int> gPendingSignal{0};  ///< what arrived while one lived

/// Removes the temporaries, then ends the process as `signal` would have.
void dieOf(int signal) {
    removeRegisteredTemporaries();
    struct sigaction fallback {};
    fallback.sa_handler = SIG_DFL;
    sigemptyset(&fallback.sa_mask);
    ::sigaction(signal, &fallback, nullptr);
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, signal);
    ::pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
    ::raise(signal);
}

void onSignal(int signal) {
    if (gCommitting.load() > 0) {
        int none = 0;
        gPendingSignal.compare_exchange_strong(none, signal);
        return;
    }
    dieOf(signal);
}

}  // namespace

TempRegistration::TempRegistration(const std::filesystem::path& path, Kind kind) {
    const std::string& text = path.native();
    if (text.size() >= kPathBytes) return;
    for (int k = 0; k < kSlots; ++k) {
        int expected = 0;
        if (!gSlots[k].state.compare_exchange_strong(expected, 1)) continue;
        std::memcpy(gSlots[k].path, text.c_str(), text.size() + 1);
        gSlots[k].kind.store(kind == Kind::Directory ? 1 : 0);
        gSlots[k].state.store(2);
        _slot = k;
        return;
    }
}

TempRegistration::TempRegistration(TempRegistration&& other) noexcept
    : _slot(std::exchange(other._slot, -1)) {}

TempRegistration& TempRegistration::operator=(TempRegistration&& other) noexcept {
    if (this != &other) {
        release();
        _slot = std::exchange(other._slot, -1);
    }
    return *this;
}

TempRegistration::~TempRegistration() { release(); }

void TempRegistration::release() {
    if (_slot >= 0) gSlots[_slot].state.store(0);
    _slot = -1;
}

void removeRegisteredTemporaries() {
    for (Slot& slot : gSlots) {
        if (slot.state.load() != 2) continue;
        if (slot.kind.load() == 1)
            removeDirectory(slot.path);
        else
            ::unlink(slot.path);
    }
}

void installSignalCleanup() {
    for (int signal : kSignals) {
        struct sigaction current {};
        if (::sigaction(signal, nullptr, &current) != 0 || current.sa_handler == SIG_IGN) continue;
        struct sigaction action {};
        action.sa_handler = onSignal;
        sigemptyset(&action.sa_mask);
        // A second signal during the cleanup waits for it (then ends the process).
        for (int other : kSignals) sigaddset(&action.sa_mask, other);
        ::sigaction(signal, &action, nullptr);
    }
}

CommitGuard::CommitGuard() { gCommitting.fetch_add(1); }

CommitGuard::~CommitGuard() {
    if (gCommitting.fetch_sub(1) == 1)
        if (const int signal = gPendingSignal.exchange(0); signal != 0) dieOf(signal);
}

}  // namespace terracast::io
