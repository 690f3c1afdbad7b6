#include <terracast/io/OutputSet.h>

#include <cerrno>
#include <cstring>

#include <sys/stat.h>
#include <unistd.h>

namespace terracast::io {

namespace fs = std::filesystem;

Result<StagedFile*> OutputSet::stage(const fs::path& target, StagedFile::Kind kind,
                                     const std::string& what) {
    using R = Result<StagedFile*>;
    auto staged = StagedFile::create(target, kind, what);
    if (!staged) return R::failure(staged.error());
    _files.push_back(std::make_unique<StagedFile>(std::move(staged).value()));
    return R(_files.back().get());
}

Status OutputSet::commit() {
    const CommitGuard guard;  // a SIGTERM now waits until every rename is done or undone
    // Backups of the regular files about to be replaced: hard links beside them
    // (cheap, same directory), registered like any temporary.
    struct Backup {
        fs::path path;
        TempRegistration registration;
    };
    std::vector<Backup> backups(_files.size());
    auto dropBackups = [&] {
        for (Backup& b : backups)
            if (!b.path.empty()) ::unlink(b.path.c_str());
    };
    for (std::size_t k = 0; k < _files.size(); ++k) {
        const fs::path& target = _files[k]->target();
        struct stat st {};
        if (::lstat(target.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
        for (int attempt = 0; attempt < 4 && backups[k].path.empty(); ++attempt) {
            auto name = StagedFile::create(target, StagedFile::Kind::Descriptor, "a backup");
            if (!name) break;
            const fs::path backup = name->writePath();
            name->discard();  // only its unique name is wanted
            TempRegistration registration(backup, TempRegistration::Kind::File);
            if (::link(target.c_str(), backup.c_str()) == 0)
                backups[k] = Backup{backup, std::move(registration)};
        }
        // No backup (a file system without hard links): that target cannot be put
        // back, which only matters if a later rename fails.
    }
    for (std::size_t k = 0; k < _files.size(); ++k) {
        if (auto ok = _files[k]->commit(); !ok) {
            // Undo the renames done so far: the old file back, or no file.
            for (std::size_t i = 0; i < k; ++i) {
                const fs::path& target = _files[i]->target();
                if (!backups[i].path.empty()) {
                    if (::rename(backups[i].path.c_str(), target.c_str()) == 0)
                        backups[i].path.clear();
                } else {
                    ::unlink(target.c_str());
                }
            }
            dropBackups();
            _files.clear();  // removes the remaining temporaries
            return ok;
        }
    }
    dropBackups();
    _files.clear();
    return success();
}

}  // namespace terracast::io
