#include <terracast/io/SourceFingerprint.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <vector>

#include <cpl_conv.h>
#include <cpl_minixml.h>
#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <terracast/io/InputFile.h>
#include <terracast/io/Limits.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

/// VRTs referring to VRTs: deeper than this is refused (GDAL refuses loops itself).
constexpr int kMaxVrtDepth = 16;

std::string statLine(const std::string& path, const struct stat& st) {
    const long long mtimeNs = (long long)(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
    const long long ctimeNs = (long long)(st.st_ctim.tv_sec) * 1000000000LL + st.st_ctim.tv_nsec;
    return path + "\t" + std::to_string((long long)st.st_size) + "\t" + std::to_string(mtimeNs) +
           "\t" + std::to_string(ctimeNs) + "\t" + std::to_string((unsigned long long)st.st_ino) +
           "\n";
}

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}
std::string upper(std::string s) {
    for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
    return s;
}

/// The names GDAL may read beside `path` (PAM .aux.xml, HFA .aux, overviews, masks,
/// ESRI .prj and .hdr, world files), lower- and upper-case where GDAL tries both.
std::vector<std::string> sidecarCandidates(const fs::path& path) {
    const std::string full = path.string();
    const std::string ext = path.extension().string();  // ".tif"
    const std::string stem = (path.parent_path() / path.stem()).string();
    std::vector<std::string> c = {full + ".aux.xml", full + ".aux", stem + ".aux", full + ".ovr",
                                  full + ".OVR",     full + ".msk", full + ".MSK", stem + ".prj",
                                  stem + ".PRJ",     stem + ".hdr", stem + ".HDR", full + ".hdr",
                                  stem + ".wld",     stem + ".WLD"};
    if (ext.size() >= 3) {
        const std::string e = ext.substr(1);
        const std::string shortWorld = std::string(1, e.front()) + e.back() + "w";  // .tfw
        for (const std::string& w : {shortWorld, e + "w"}) {
            c.push_back(stem + "." + lower(w));
            c.push_back(stem + "." + upper(w));
        }
    }
    return c;
}

struct Walker {
    SourceFingerprint& fp;
    std::set<std::string> seen;
    /// Per directory: the names of its entries that are not regular files or
    /// directories (FIFOs, sockets, devices, links to them), listed once.
    std::map<std::string, std::vector<std::string>> oddEntries;

    /// GDAL's metadata readers look for more names beside a file than any list
    /// holds (_rpc.txt, .RPB, .IMD, _MTL.txt, ...), nearly all starting with its
    /// stem: none of those may be a FIFO or device.
    Status checkNeighbours(const fs::path& path) {
        const std::string dir = path.parent_path().string();
        auto [at, fresh] = oddEntries.try_emplace(dir);
        if (fresh) {
            std::error_code ec;
            for (const auto& e : fs::directory_iterator(dir.empty() ? "." : dir, ec)) {
                std::error_code typeError;
                const auto type = e.status(typeError).type();
                if (!typeError && type != fs::file_type::regular &&
                    type != fs::file_type::directory && type != fs::file_type::not_found)
                    at->second.push_back(e.path().filename().string());
            }
        }
        const std::string stem = lower(path.stem().string());
        for (const std::string& name : at->second)
            if (lower(name).rfind(stem, 0) == 0 && name != path.filename().string())
                return Status::failure((path.parent_path() / name).string() +
                                       ": is not a regular file (a pipe, socket or device), and "
                                       "GDAL may read it beside " +
                                       path.string());
        return success();
    }

    /// Adds the present sidecars of `path`; a sidecar that is not a regular file
    /// would block GDAL's open, so it is an error.
    Status addSidecars(const fs::path& path) {
        for (const std::string& candidate : sidecarCandidates(path)) {
            struct stat st {};
            if (::stat(candidate.c_str(), &st) != 0) continue;
            if (!S_ISREG(st.st_mode))
                return Status::failure(candidate +
                                       ": is not a regular file (a pipe, socket or "
                                       "device), and GDAL would read it beside " +
                                       path.string());
            if (seen.insert(candidate).second) fp.text += statLine(candidate, st);
        }
        return success();
    }

    /// The local file behind a VRT member name: the archive of /vsizip/ and the like,
    /// the path of vrt://; empty for in-memory files. Network sources are refused.
    Result<std::string> localFile(const std::string& member, const std::string& vrt) {
        using R = Result<std::string>;
        if (member.rfind("/vsimem/", 0) == 0) return R(std::string());
        for (const char* archive : {"/vsizip/", "/vsigzip/", "/vsitar/", "/vsi7z/"}) {
            const std::string prefix = archive;
            if (member.rfind(prefix, 0) != 0) continue;
            // The longest leading part that is a file: the archive.
            std::string rest = member.substr(prefix.size());
            if (rest.rfind("{", 0) == 0) rest = rest.substr(1, rest.find('}') - 1);
            for (fs::path p = rest; !p.empty() && p != p.root_path(); p = p.parent_path()) {
                struct stat st {};
                if (::stat(p.c_str(), &st) == 0 && !S_ISDIR(st.st_mode)) return R(p.string());
            }
            return R(rest);
        }
        if (member.rfind("/vsi", 0) == 0)
            return R::failure(vrt + ": member " + member +
                              " is a network or virtual source; terracast reads local files");
        if (member.rfind("vrt://", 0) == 0) return R(member.substr(6, member.find('?') - 6));
        return R(member);
    }

    /// A VRT's member files: every SourceFilename and SourceDataset, anywhere in it.
    Status addVrtMembers(const fs::path& vrt, int depth) {
        if (depth > kMaxVrtDepth)
            return Status::failure(vrt.string() + ": VRTs nested more than " +
                                   std::to_string(kMaxVrtDepth) + " deep");
        auto text = readTextInput(vrt, "a VRT file", kMaxVrtBytes);
        if (!text) return Status::failure(text.error());
        CPLXMLNode* root = CPLParseXMLString(text->c_str());
        if (!root) return success();  // not XML: GDAL reports it when it opens the file
        std::vector<std::pair<std::string, bool>> members;  // name, relative to the VRT
        auto visit = [&](auto&& self, const CPLXMLNode* node) -> void {
            for (; node; node = node->psNext) {
                if (node->eType != CXT_Element) continue;
                if (EQUAL(node->pszValue, "SourceFilename") ||
                    EQUAL(node->pszValue, "SourceDataset")) {
                    const char* value = CPLGetXMLValue(node, nullptr, "");
                    const bool relative = CPLTestBool(CPLGetXMLValue(node, "relativeToVRT", "0"));
                    if (value && *value) members.emplace_back(value, relative);
                }
                self(self, node->psChild);
            }
        };
        visit(visit, root);
        CPLDestroyXMLNode(root);
        for (const auto& [name, relative] : members) {
            auto local = localFile(name, vrt.string());
            if (!local) return Status::failure(local.error());
            if (local->empty()) continue;
            fs::path member = local.value();
            if (relative || member.is_relative()) member = vrt.parent_path() / member;
            if (auto ok = addFile(member, depth + 1, vrt.string()); !ok) return ok;
        }
        return success();
    }

    /// Adds `path` (a source, or a member of `parent`), its sidecars and members.
    Status addFile(const fs::path& path, int depth, const std::string& parent) {
        struct stat st {};
        const std::string name = path.string();
        if (::stat(name.c_str(), &st) != 0) {
            if (parent.empty())
                return Status::failure(name + ": " +
                                       (errno == ENOENT ? std::string("no such file")
                                                        : std::string(std::strerror(errno))));
            // A missing member: GDAL says so when it reads; the name still counts.
            if (seen.insert(name).second) fp.text += name + "\tmissing\n";
            return success();
        }
        if (S_ISDIR(st.st_mode))
            return Status::failure(
                name + (parent.empty() ? ": is a directory; pass the DEM files it holds"
                                       : ": is a directory, named as a member of " + parent));
        if (!S_ISREG(st.st_mode))
            return Status::failure(name + ": is not a regular file (a pipe, socket or device)" +
                                   (parent.empty() ? std::string() : ", named in " + parent));
        if (!seen.insert(name).second) return success();
        fp.text += statLine(name, st);
        if (auto ok = addSidecars(path); !ok) return ok;
        if (auto ok = checkNeighbours(path); !ok) return ok;
        const std::string ext = lower(path.extension().string());
        if (ext == ".vrt") return addVrtMembers(path, depth);
        return success();
    }
};

}  // namespace

Result<SourceFingerprint> fingerprintSources(const std::vector<std::string>& files) {
    using R = Result<SourceFingerprint>;
    SourceFingerprint fp;
    Walker walker{fp, {}, {}};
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
        if (!S_ISREG(st.st_mode))
            return R::failure(file + ": is not a regular file (a pipe, socket or device)");
        if (::access(file.c_str(), R_OK) != 0)
            return R::failure(file + ": cannot read: " + std::strerror(errno));
        std::error_code ec;
        const auto canonical = fs::canonical(file, ec);
        const std::string path = ec ? fs::absolute(file).string() : canonical.string();
        fp.canonicalPaths.push_back(path);
        if (auto ok = walker.addFile(path, 0, {}); !ok) return R::failure(ok.error());
    }
    fp.text += std::string("GDAL ") + GDALVersionInfo("RELEASE_NAME") + "\n";
    return R(std::move(fp));
}

}  // namespace terracast::io
