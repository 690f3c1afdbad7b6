#include <terracast/io/SourceFingerprint.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <cpl_vsi.h>
#include <gdal.h>
#include <sys/stat.h>
#include <unistd.h>

namespace terracast::io {

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t seed) {
    constexpr std::uint64_t kPrime = 0x100000001b3ull;
    const auto* p = static_cast<const unsigned char*>(data);
    std::uint64_t h = seed;
    for (std::size_t k = 0; k < bytes; ++k) {
        h ^= p[k];
        h *= kPrime;
    }
    return h;
}

Result<SourceFingerprint> fingerprintSources(const std::vector<std::string>& files) {
    using R = Result<SourceFingerprint>;
    SourceFingerprint fp;
    for (const auto& file : files) {
        if (file.rfind("/vsimem/", 0) == 0) {  // GDAL's in-memory files (tests, fuzzing)
            VSIStatBufL vst{};
            if (VSIStatL(file.c_str(), &vst) != 0 || !VSI_ISREG(vst.st_mode))
                return R::failure(file + ": no such in-memory file");
            fp.canonicalPaths.push_back(file);
            fp.text += file + "\t" + std::to_string((long long)vst.st_size) + "\t" +
                       std::to_string((long long)vst.st_mtime) + "\n";
            continue;
        }
        struct stat st {};
        if (::stat(file.c_str(), &st) != 0)
            return R::failure(file + ": " +
                              (errno == ENOENT ? std::string("no such file")
                                               : std::string(std::strerror(errno))));
        if (S_ISDIR(st.st_mode))
            return R::failure(file + ": is a directory; pass the DEM files it holds");
        // A FIFO or a device would block or stream forever inside GDAL.
        if (!S_ISREG(st.st_mode))
            return R::failure(file + ": is not a regular file (a pipe, socket or device)");
        if (::access(file.c_str(), R_OK) != 0)
            return R::failure(file + ": cannot read: " + std::strerror(errno));
        std::error_code ec;
        const auto canonical = std::filesystem::canonical(file, ec);
        const std::string path = ec ? std::filesystem::absolute(file).string() : canonical.string();
        const long long mtimeNs =
            (long long)(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
        fp.canonicalPaths.push_back(path);
        fp.text += path + "\t" + std::to_string((long long)st.st_size) + "\t" +
                   std::to_string(mtimeNs) + "\n";
    }
    fp.text += std::string("GDAL ") + GDALVersionInfo("RELEASE_NAME") + "\n";
    return R(std::move(fp));
}

}  // namespace terracast::io
