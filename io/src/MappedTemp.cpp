#include "MappedTemp.h"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

namespace terracast::io::detail {

namespace fs = std::filesystem;

Result<MappedTemp> MappedTemp::create(const fs::path& target, std::uint64_t bytes,
                                      const std::string& what) {
    using R = Result<MappedTemp>;
    auto staged = StagedFile::create(target, StagedFile::Kind::Descriptor, what, 0644,
                                     /*keepExtension=*/false);
    if (!staged) return R::failure(staged.error());
    MappedTemp t;
    t._staged.emplace(std::move(staged).value());
    const std::string temp = t._staged->writePath().string();
    if (const int e = ::posix_fallocate(t._staged->fd(), 0, off_t(bytes)); e != 0)
        return R::failure(temp + ": cannot reserve " + std::to_string(bytes) +
                          " bytes: " + std::strerror(e));
    auto mapping = MappedFile::map(t._staged->fd(), t._staged->writePath(), std::size_t(bytes),
                                   MappedFile::Access::ReadWrite);
    if (!mapping) return R::failure(mapping.error());
    t._mapping = std::move(mapping).value();
    return R(std::move(t));
}

Result<MappedTemp::Committed> MappedTemp::commit() {
    using R = Result<Committed>;
    const std::string temp = _staged->writePath().string();
    if (auto ok = _mapping.checkIntact(); !ok) return R::failure(ok.error());
    if (::msync(_mapping.writableData(), _mapping.size(), MS_SYNC) != 0)
        return R::failure(_staged->failureText(std::strerror(errno)));
    if (auto ok = _mapping.checkIntact(); !ok) return R::failure(ok.error());
    if (auto ok = _staged->finish(_mapping.size()); !ok) return R::failure(ok.error());
    Committed c;
    const fs::path target = _staged->target();
    if (auto ok = _staged->commit(); ok) {
        c.saved = true;
        if (auto ro = _mapping.makeReadOnly(target); !ro) return R::failure(ro.error());
    } else {
        // The temporary is unlinked (commit removed it) but still mapped: the data
        // serve this run.
        c.whyNotSaved = ok.error();
        if (auto ro = _mapping.makeReadOnly(temp); !ro) return R::failure(ro.error());
    }
    c.mapping = std::move(_mapping);
    return R(std::move(c));
}

}  // namespace terracast::io::detail
