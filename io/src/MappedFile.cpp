#include <terracast/io/MappedFile.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <terracast/io/UniqueFd.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

/// What the SIGBUS handler knows of a mapping: plain atomics, no locks. A slot is
/// free (0), being filled (1) or live (2).
struct BusSlot {
    std::atomic<int> state{0};
    std::atomic<std::uintptr_t> base{0};
    std::atomic<std::size_t> bytes{0};
    std::atomic<int> prot{PROT_READ};
    std::atomic<int> faulted{0};
};
constexpr int kBusSlots = 256;
BusSlot gBusSlots[kBusSlots];
struct sigaction gPreviousBus {};

void onBus(int signal, siginfo_t* info, void* context) {
    const auto address = reinterpret_cast<std::uintptr_t>(info->si_addr);
    for (BusSlot& slot : gBusSlots) {
        if (slot.state.load() != 2) continue;
        const std::uintptr_t base = slot.base.load();
        const std::size_t bytes = slot.bytes.load();
        if (address < base || address - base >= bytes) continue;
        // Zero pages over the whole mapping (no memory is used until written): the
        // faulting read is retried and succeeds; checkIntact() reports the damage.
        void* replaced = ::mmap(reinterpret_cast<void*>(base), bytes, slot.prot.load(),
                                MAP_PRIVATE | MAP_ANONYMOUS | MAP_FIXED | MAP_NORESERVE, -1, 0);
        if (replaced != MAP_FAILED) {
            slot.faulted.store(1);
            return;
        }
        break;
    }
    // Not a fault in a mapping of ours: what would have happened without us.
    if ((gPreviousBus.sa_flags & SA_SIGINFO) && gPreviousBus.sa_sigaction) {
        gPreviousBus.sa_sigaction(signal, info, context);
        return;
    }
    if (!(gPreviousBus.sa_flags & SA_SIGINFO) && gPreviousBus.sa_handler != SIG_DFL &&
        gPreviousBus.sa_handler != SIG_IGN) {
        gPreviousBus.sa_handler(signal);
        return;
    }
    struct sigaction fallback {};
    fallback.sa_handler = SIG_DFL;
    sigemptyset(&fallback.sa_mask);
    ::sigaction(SIGBUS, &fallback, nullptr);  // the access faults again, fatally
}

void installBusHandler() {
    static std::once_flag once;
    std::call_once(once, [] {
        struct sigaction action {};
        action.sa_sigaction = onBus;
        sigemptyset(&action.sa_mask);
        action.sa_flags = SA_SIGINFO | SA_NODEFER;
        ::sigaction(SIGBUS, &action, &gPreviousBus);
    });
}

int claimSlot(void* base, std::size_t bytes, int prot) {
    for (int k = 0; k < kBusSlots; ++k) {
        int expected = 0;
        if (!gBusSlots[k].state.compare_exchange_strong(expected, 1)) continue;
        gBusSlots[k].base.store(reinterpret_cast<std::uintptr_t>(base));
        gBusSlots[k].bytes.store(bytes);
        gBusSlots[k].prot.store(prot);
        gBusSlots[k].faulted.store(0);
        gBusSlots[k].state.store(2);
        return k;
    }
    return -1;
}

bool sameTime(const timespec& a, const timespec& b) {
    return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec;
}

}  // namespace

struct MappedFile::State {
    UniqueFd fd;
    fs::path path;
    unsigned char* base = nullptr;
    std::size_t bytes = 0;
    Access access = Access::ReadOnly;
    int slot = -1;
    struct stat baseline {};
    bool ownBaseline = false;  ///< a reader's: later changes are measured against it
    ~State();
};

namespace {
std::mutex gLiveMutex;
std::vector<const MappedFile::State*> gLive;
}  // namespace

MappedFile::State::~State() {
    {
        std::lock_guard lock(gLiveMutex);
        std::erase(gLive, this);
    }
    if (slot >= 0) gBusSlots[slot].state.store(0);
    if (base) ::munmap(base, bytes);
}

Result<MappedFile> MappedFile::map(int fd, const fs::path& path, std::size_t bytes, Access access) {
    using R = Result<MappedFile>;
    const std::string name = path.string();
    if (bytes == 0) return R::failure(name + ": nothing to map");
    auto state = std::make_unique<State>();
    state->fd = UniqueFd(::fcntl(fd, F_DUPFD_CLOEXEC, 0));
    if (!state->fd) return R::failure(name + ": cannot map: " + std::strerror(errno));
    state->path = path;
    state->access = access;
    // Held exclusively: someone is changing it. No locks on this file system
    // (ENOLCK, ENOSYS): mapped all the same, the SIGBUS handler still covers it.
    if (access == Access::ReadOnly && ::flock(state->fd.get(), LOCK_SH | LOCK_NB) != 0 &&
        errno == EWOULDBLOCK)
        return R::failure(name + ": locked by a program that is changing it");
    installBusHandler();
    const int prot = access == Access::ReadOnly ? PROT_READ : PROT_READ | PROT_WRITE;
    void* base = ::mmap(nullptr, bytes, prot, MAP_SHARED, state->fd.get(), 0);
    if (base == MAP_FAILED) return R::failure(name + ": cannot map: " + std::strerror(errno));
    state->base = static_cast<unsigned char*>(base);
    state->bytes = bytes;
    state->slot = claimSlot(base, bytes, prot);
    if (::fstat(state->fd.get(), &state->baseline) != 0)
        return R::failure(name + ": cannot stat: " + std::strerror(errno));
    state->ownBaseline = access == Access::ReadOnly;
    {
        std::lock_guard lock(gLiveMutex);
        gLive.push_back(state.get());
    }
    MappedFile file;
    file._state = std::move(state);
    return R(std::move(file));
}

MappedFile::MappedFile() = default;
MappedFile::MappedFile(MappedFile&&) noexcept = default;
MappedFile& MappedFile::operator=(MappedFile&&) noexcept = default;
MappedFile::~MappedFile() = default;

const unsigned char* MappedFile::data() const { return _state ? _state->base : nullptr; }
unsigned char* MappedFile::writableData() {
    return _state && _state->access == Access::ReadWrite ? _state->base : nullptr;
}
std::size_t MappedFile::size() const { return _state ? _state->bytes : 0; }
const fs::path& MappedFile::path() const {
    static const fs::path none;
    return _state ? _state->path : none;
}
bool MappedFile::faulted() const {
    return _state && _state->slot >= 0 && gBusSlots[_state->slot].faulted.load() != 0;
}

Status MappedFile::makeReadOnly(const fs::path& path) {
    if (!_state) return Status::failure(path.string() + ": nothing mapped");
    State& s = *_state;
    s.path = path;
    if (::mprotect(s.base, s.bytes, PROT_READ) != 0)
        return Status::failure(path.string() +
                               ": cannot protect the mapping: " + std::strerror(errno));
    if (s.slot >= 0) gBusSlots[s.slot].prot.store(PROT_READ);
    s.access = Access::ReadOnly;
    // The writer's exclusive lock on this open file becomes a reader's shared one.
    ::flock(s.fd.get(), LOCK_SH | LOCK_NB);
    if (::fstat(s.fd.get(), &s.baseline) != 0)
        return Status::failure(path.string() + ": cannot stat: " + std::strerror(errno));
    s.ownBaseline = true;
    return success();
}

namespace {

/// MappedFile::checkIntact for one mapping's state.
Status checkState(const MappedFile::State& s);

}  // namespace

Status MappedFile::checkIntact() const { return _state ? checkState(*_state) : success(); }

Status checkMappedFiles() {
    std::lock_guard lock(gLiveMutex);
    for (const MappedFile::State* s : gLive)
        if (auto ok = checkState(*s); !ok) return ok;
    return success();
}

namespace {

Status checkState(const MappedFile::State& s) {
    auto changed = [&](const std::string& how) {
        return Status::failure(s.path.string() + ": the cache changed while in use (" + how +
                               "); rerun");
    };
    if (s.slot >= 0 && gBusSlots[s.slot].faulted.load() != 0)
        return changed("truncated or rewritten by another program");
    struct stat now {};
    if (::fstat(s.fd.get(), &now) != 0) return changed(std::strerror(errno));
    if (std::uint64_t(now.st_size) < s.bytes) return changed("truncated by another program");
    // A rename over the file (another builder's cache replacing this one: the last
    // rename wins) unlinks it, which moves its change time and nothing else: its bytes
    // are still the ones that were checked.
    const bool onlyUnlinked = now.st_nlink == 0 && s.baseline.st_nlink > 0;
    if (s.ownBaseline &&
        (now.st_size != s.baseline.st_size || !sameTime(now.st_mtim, s.baseline.st_mtim) ||
         (!sameTime(now.st_ctim, s.baseline.st_ctim) && !onlyUnlinked)))
        return changed("rewritten by another program");
    return success();
}

}  // namespace

}  // namespace terracast::io
