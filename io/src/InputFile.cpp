#include <terracast/io/InputFile.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>

namespace terracast::io {

namespace {

Status typeError(const std::filesystem::path& path, const std::string& what, mode_t mode) {
    if (S_ISDIR(mode)) return Status::failure(path.string() + ": is a directory, not " + what);
    return Status::failure(path.string() + ": is not a regular file (a pipe, socket or device)");
}

}  // namespace

bool isGdalVirtualPath(std::string_view path) { return path.rfind("/vsi", 0) == 0; }

Status checkRegularInput(const std::filesystem::path& path, const std::string& what) {
    if (isGdalVirtualPath(path.native()))
        return Status::failure(path.string() + ": " + what +
                               " must be a local file, not a GDAL virtual path");
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        return Status::failure(path.string() +
                               (errno == ENOENT || errno == ENOTDIR
                                    ? std::string(": no such file")
                                    : ": cannot read " + what + ": " + std::strerror(errno)));
    if (!S_ISREG(st.st_mode)) return typeError(path, what, st.st_mode);
    return success();
}

Result<UniqueFd> openRegularInput(const std::filesystem::path& path, const std::string& what) {
    using R = Result<UniqueFd>;
    if (auto ok = checkRegularInput(path, what); !ok) return R::failure(ok.error());
    UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC));
    if (!fd)
        return R::failure(path.string() + ": cannot read " + what + ": " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd.get(), &st) != 0)
        return R::failure(path.string() + ": cannot read " + what + ": " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) return R::failure(typeError(path, what, st.st_mode).error());
    const int flags = ::fcntl(fd.get(), F_GETFL);
    if (flags >= 0) ::fcntl(fd.get(), F_SETFL, flags & ~O_NONBLOCK);
    return R(std::move(fd));
}

Result<std::string> readTextInput(const std::filesystem::path& path, const std::string& what,
                                  std::uint64_t maxBytes) {
    using R = Result<std::string>;
    auto fd = openRegularInput(path, what);
    if (!fd) return R::failure(fd.error());
    auto tooLarge = [&](std::uint64_t bytes) {
        return R::failure(path.string() + ": is " + std::to_string(bytes) +
                          (bytes > maxBytes ? " bytes or more" : " bytes") + ", over the " +
                          std::to_string(maxBytes) + "-byte limit for " + what);
    };
    struct stat st {};
    if (::fstat(fd->get(), &st) == 0 && std::uint64_t(st.st_size) > maxBytes)
        return tooLarge(std::uint64_t(st.st_size));
    std::string text;
    text.resize(std::size_t(std::max<off_t>(st.st_size, 0)) + 1);
    std::size_t used = 0;
    for (;;) {
        if (used == text.size()) {
            if (used > maxBytes) return tooLarge(used);
            text.resize(std::min<std::uint64_t>(maxBytes + 1, used * 2 + 4096));
        }
        const ssize_t n = ::read(fd->get(), text.data() + used, text.size() - used);
        if (n < 0) {
            if (errno == EINTR) continue;
            return R::failure(path.string() + ": cannot read " + what + ": " +
                              std::strerror(errno));
        }
        if (n == 0) break;
        used += std::size_t(n);
    }
    if (used > maxBytes) return tooLarge(used);
    text.resize(used);
    return R(std::move(text));
}

}  // namespace terracast::io
