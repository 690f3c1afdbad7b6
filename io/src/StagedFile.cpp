#include <terracast/io/StagedFile.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

std::string errnoText(int e = errno) { return std::strerror(e); }

/// The host name as it may appear in a file name: [A-Za-z0-9-], at most 32 bytes.
const std::string& hostTag() {
    static const std::string tag = [] {
        char name[256] = {};
        if (::gethostname(name, sizeof name - 1) != 0) return std::string("host");
        std::string t;
        for (const char* c = name; *c && t.size() < 32; ++c)
            if ((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
                *c == '-')
                t += *c;
        return t.empty() ? std::string("host") : t;
    }();
    return tag;
}

std::uint64_t randomBits() {
    std::uint64_t v = 0;
    if (::getrandom(&v, sizeof v, 0) == ssize_t(sizeof v)) return v;
    // No getrandom (very old kernel, seccomp): time and address bits are still
    // unpredictable enough to keep names apart; O_EXCL keeps them safe.
    static std::atomic<std::uint64_t> counter{0};
    return std::uint64_t(::getpid()) * 0x9e3779b97f4a7c15ull ^ std::uint64_t(std::time(nullptr)) ^
           (reinterpret_cast<std::uintptr_t>(&v) << 16) ^ counter++;
}

/// `NAME.tmp.HOST.PID.RANDOM[EXT]`: kept under 255 bytes by shortening NAME.
std::string temporaryName(const fs::path& target, bool keepExtension) {
    const std::string ext = keepExtension ? target.extension().string() : std::string();
    std::string stem = keepExtension ? target.stem().string() : target.filename().string();
    char tail[96];
    std::snprintf(tail, sizeof tail, ".tmp.%s.%d.%016llx", hostTag().c_str(), int(::getpid()),
                  static_cast<unsigned long long>(randomBits()));
    const std::size_t room = 255 - std::strlen(tail) - std::min<std::size_t>(ext.size(), 32);
    if (stem.size() > room) stem.resize(room);
    return stem + tail + (ext.size() <= 32 ? ext : std::string());
}

fs::path directoryOf(const fs::path& target) {
    return target.has_parent_path() ? target.parent_path() : fs::path(".");
}

/// Whether process `pid` may still be writing: it exists and is not a zombie.
bool processAlive(pid_t pid) {
    if (::kill(pid, 0) != 0) return errno != ESRCH;  // EPERM: alive, someone else's
    char path[64];
    std::snprintf(path, sizeof path, "/proc/%d/stat", int(pid));
    FILE* f = std::fopen(path, "r");
    if (!f) return true;
    char line[512];
    const std::size_t n = std::fread(line, 1, sizeof line - 1, f);
    std::fclose(f);
    line[n] = 0;
    // "pid (comm) state ...": the state follows the last ')'.
    char state = 0;
    if (const char* close = std::strrchr(line, ')'); close && close[1] == ' ') state = close[2];
    return state != 'Z' && state != 'X';
}

}  // namespace

mode_t processUmask() {
    static const mode_t mask = [] {
        // /proc/self/status says it without changing it (umask(2) would, briefly,
        // for every thread).
        if (FILE* f = std::fopen("/proc/self/status", "r")) {
            char line[256];
            while (std::fgets(line, sizeof line, f))
                if (std::strncmp(line, "Umask:", 6) == 0) {
                    std::fclose(f);
                    return mode_t(std::strtoul(line + 6, nullptr, 8));
                }
            std::fclose(f);
        }
        const mode_t m = ::umask(022);
        ::umask(m);
        return m;
    }();
    return mask;
}

Status checkWritableTarget(const fs::path& target) {
    const fs::path dir = directoryOf(target);
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        return Status::failure(target.string() + ": directory " + dir.string() + " does not exist");
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
        return Status::failure(target.string() + ": directory " + dir.string() +
                               " is not writable");
    if (::lstat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
        return Status::failure(target.string() +
                               (S_ISDIR(st.st_mode)
                                    ? std::string(": is a directory")
                                    : std::string(": exists and is not a regular file (a pipe, "
                                                  "socket or device); not replacing it")));
    return success();
}

std::string StagedFile::failureText(const std::string& why) const {
    return _target.string() + ": cannot write " + _what + (why.empty() ? "" : ": " + why);
}

Result<StagedFile> StagedFile::create(const fs::path& target, Kind kind, const std::string& what,
                                      mode_t finalMode, bool keepExtension) {
    using R = Result<StagedFile>;
    if (auto ok = checkWritableTarget(target); !ok) return R::failure(ok.error());
    StagedFile f;
    f._target = target;
    f._what = what;
    f._kind = kind;
    f._finalMode = finalMode & ~processUmask() & 0777;
    const fs::path dir = directoryOf(target);
    if (kind == Kind::PrivateDirectory) {
        std::string pattern = (dir / temporaryName(target, false)).string();
        pattern.resize(pattern.size() - 16);  // the random part: mkdtemp's own
        pattern += "XXXXXX";
        // mkdtemp names the directory as it makes it, so it is registered after:
        // a signal in between waits for the registration (else the directory stays).
        const CommitGuard guard;
        if (!::mkdtemp(pattern.data()))
            return R::failure(f.failureText("cannot create a private directory: " + errnoText()));
        f._temp = pattern;
        f._registration = TempRegistration(f._temp, TempRegistration::Kind::Directory);
        f._writePath = f._temp / target.filename();
        return R(std::move(f));
    }
    // The create can only fail on a name someone planted (O_EXCL) or on a stale
    // sweep that removed our file before we locked it: then try a new name.
    for (int attempt = 0; attempt < 8; ++attempt) {
        const fs::path temp = dir / temporaryName(target, keepExtension);
        TempRegistration registration(temp, TempRegistration::Kind::File);
        UniqueFd fd(::open(temp.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600));
        if (!fd) {
            if (errno == EEXIST || errno == ELOOP) continue;
            return R::failure(f.failureText("cannot create " + temp.string() + ": " + errnoText()));
        }
        // Locked while written: removeStaleTemporaries leaves a locked file alone.
        struct stat opened {
        }, named{};
        // A file system without locks (ENOLCK, ENOSYS) cannot be swept either: go on.
        const bool locked = ::flock(fd.get(), LOCK_EX | LOCK_NB) == 0 || errno != EWOULDBLOCK;
        const bool mine = locked && ::fstat(fd.get(), &opened) == 0 &&
                          ::lstat(temp.c_str(), &named) == 0 && opened.st_dev == named.st_dev &&
                          opened.st_ino == named.st_ino;
        if (!mine) continue;  // swept before the lock: that name is gone, take another
        f._temp = temp;
        f._writePath = temp;
        f._fd = std::move(fd);
        f._registration = std::move(registration);
        return R(std::move(f));
    }
    return R::failure(f.failureText("cannot create a temporary file in " + dir.string()));
}

StagedFile::StagedFile(StagedFile&& o) noexcept
    : _target(std::move(o._target)),
      _temp(std::exchange(o._temp, {})),
      _writePath(std::move(o._writePath)),
      _what(std::move(o._what)),
      _kind(o._kind),
      _finalMode(o._finalMode),
      _fd(std::move(o._fd)),
      _registration(std::move(o._registration)),
      _finished(o._finished) {}

StagedFile& StagedFile::operator=(StagedFile&& o) noexcept {
    if (this != &o) {
        discard();
        _target = std::move(o._target);
        _temp = std::exchange(o._temp, {});
        _writePath = std::move(o._writePath);
        _what = std::move(o._what);
        _kind = o._kind;
        _finalMode = o._finalMode;
        _fd = std::move(o._fd);
        _registration = std::move(o._registration);
        _finished = o._finished;
    }
    return *this;
}

StagedFile::~StagedFile() { discard(); }

void StagedFile::discard() {
    _fd.reset();
    if (!_temp.empty()) {
        std::error_code ec;
        if (_kind == Kind::PrivateDirectory)
            fs::remove_all(_temp, ec);
        else
            ::unlink(_temp.c_str());
    }
    _temp.clear();
    _registration.release();
}

Status StagedFile::write(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    while (bytes > 0) {
        const ssize_t n = ::write(_fd.get(), p, bytes);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return Status::failure(failureText(n < 0 ? errnoText() : "short write"));
        p += n;
        bytes -= std::size_t(n);
    }
    return success();
}

Status StagedFile::finish(std::optional<std::uint64_t> expectedBytes) {
    if (_temp.empty()) return Status::failure(failureText("nothing was staged"));
    struct stat st {};
    if (_kind == Kind::PrivateDirectory) {
        UniqueFd fd(::open(_writePath.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
        if (!fd || ::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode))
            return Status::failure(failureText("the writer left no file"));
        if (::fsync(fd.get()) != 0) return Status::failure(failureText(errnoText()));
    } else {
        if (::fsync(_fd.get()) != 0) return Status::failure(failureText(errnoText()));
        if (::fstat(_fd.get(), &st) != 0) return Status::failure(failureText(errnoText()));
        if (st.st_nlink == 0) return Status::failure(failureText(_temp.string() + " was removed"));
        if (::fchmod(_fd.get(), _finalMode) != 0) return Status::failure(failureText(errnoText()));
        // close(2) reports what fsync may not on some file systems (NFS).
        if (_fd.reset() != 0) return Status::failure(failureText(errnoText()));
    }
    if (expectedBytes && std::uint64_t(st.st_size) != *expectedBytes)
        return Status::failure(failureText(std::to_string(st.st_size) + " bytes on disk, " +
                                           std::to_string(*expectedBytes) + " written"));
    _finished = true;
    return success();
}

Status StagedFile::commit() {
    if (!_finished) return Status::failure(failureText("not finished"));
    if (::rename(_writePath.c_str(), _target.c_str()) != 0) {
        const std::string why = errnoText();
        discard();
        return Status::failure(failureText(why));
    }
    if (_kind == Kind::PrivateDirectory) {
        std::error_code ec;
        fs::remove_all(_temp, ec);  // what else the writer left there (none expected)
    }
    _temp.clear();
    _registration.release();
    // Make the rename durable.
    const UniqueFd dir(::open(directoryOf(_target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (dir) ::fsync(dir.get());
    return success();
}

int removeStaleTemporaries(const fs::path& path) {
    const std::string prefix = path.filename().string() + ".tmp.";
    std::error_code ec;
    int removed = 0;
    for (const auto& entry : fs::directory_iterator(directoryOf(path), ec)) {
        const std::string name = entry.path().filename().string();
        if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
        const std::string tail = name.substr(prefix.size());
        struct stat named {};
        if (::lstat(entry.path().c_str(), &named) != 0 || S_ISDIR(named.st_mode)) continue;
        if (!S_ISREG(named.st_mode)) {  // a planted link or FIFO: never opened
            if (::unlink(entry.path().c_str()) == 0) ++removed;
            continue;
        }
        if (tail.find_first_not_of("0123456789") == std::string::npos) {
            // `NAME.tmp.PID` of an older terracast, which took no lock.
            if (tail.size() > 9) continue;
            const auto pid = pid_t(std::stol(tail));
            if (pid <= 0 || pid == ::getpid() || processAlive(pid)) continue;
            if (::unlink(entry.path().c_str()) == 0) ++removed;
            continue;
        }
        UniqueFd fd(::open(entry.path().c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC));
        struct stat opened {};
        if (!fd || ::fstat(fd.get(), &opened) != 0 || opened.st_ino != named.st_ino ||
            opened.st_dev != named.st_dev)
            continue;
        // Held by a live writer, or a file system without locks: leave it.
        if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) continue;
        if (::unlink(entry.path().c_str()) == 0) ++removed;
    }
    return removed;
}

}  // namespace terracast::io
