#include <terracast/io/SourceFingerprint.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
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

/// GDAL's file systems whose files sit in an archive: the container's path follows
/// the prefix, the member's path inside the archive follows the container's.
constexpr const char* kArchivePrefixes[] = {"/vsizip/", "/vsigzip/", "/vsitar/", "/vsi7z/",
                                            "/vsirar/"};

/// Whether GDAL reaches `path` over the network (HTTP, S3, Google Cloud, Azure, ...).
bool isNetworkPath(const std::string& path) {
    for (const char* prefix : {"/vsicurl", "/vsis3", "/vsigs", "/vsiaz", "/vsiadls", "/vsioss",
                               "/vsiswift", "/vsiwebhdfs", "/vsihdfs"})
        if (path.rfind(prefix, 0) == 0) return true;
    return false;
}

/// A path into an archive, as splitArchive finds its parts.
struct ArchivePath {
    std::string prefix;     ///< "/vsizip/"
    std::string container;  ///< the archive: a local file, or itself a virtual path
    std::string member;     ///< inside it; empty: the archive itself (a .gz's one file)
    bool braced = false;    ///< written "/vsizip/{CONTAINER}/MEMBER"
};

/// Whether something that is not a directory is at `path` (local or virtual).
bool isNonDirectory(const std::string& path) {
    if (isGdalVirtualPath(path)) {
        VSIStatBufL st{};
        return VSIStatExL(path.c_str(), &st, VSI_STAT_EXISTS_FLAG | VSI_STAT_NATURE_FLAG) == 0 &&
               !VSI_ISDIR(st.st_mode);
    }
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && !S_ISDIR(st.st_mode);
}

/// "/vsizip/DIR/a.zip/x/y.hgt" as prefix "/vsizip/", container "DIR/a.zip" and
/// member "x/y.hgt" ("/vsizip/{DIR/a.zip}/x/y.hgt" alike); nullopt for a path into
/// no archive. The container is the longest leading part that is not a directory,
/// or all of it when none is; a local one is looked up under `base` when relative,
/// and made canonical when it exists.
std::optional<ArchivePath> splitArchive(const std::string& path, const fs::path& base) {
    for (const char* prefix : kArchivePrefixes) {
        if (path.rfind(prefix, 0) != 0) continue;
        ArchivePath a;
        a.prefix = prefix;
        std::string rest = path.substr(a.prefix.size());
        if (rest.rfind("{", 0) == 0 && rest.find('}') != std::string::npos) {
            a.braced = true;
            a.container = rest.substr(1, rest.find('}') - 1);
            a.member = rest.substr(rest.find('}') + 1);
        } else {
            a.container = rest;
            for (std::string p = rest; !p.empty();) {
                const bool relative = !isGdalVirtualPath(p) && fs::path(p).is_relative();
                if (isNonDirectory(relative && !base.empty() ? (base / p).string() : p)) {
                    a.container = p;
                    a.member = rest.substr(p.size());
                    break;
                }
                const auto slash = p.find_last_of('/');
                if (slash == std::string::npos || slash == 0) break;
                p.resize(slash);
            }
        }
        if (!a.member.empty() && a.member.front() == '/') a.member.erase(0, 1);
        if (!isGdalVirtualPath(a.container)) {
            if (fs::path(a.container).is_relative() && !base.empty())
                a.container = (base / a.container).string();
            std::error_code ec;
            if (const auto canonical = fs::canonical(a.container, ec); !ec)
                a.container = canonical.string();
        }
        return a;
    }
    return std::nullopt;
}

/// `path` with its archive's container as splitArchive found it (canonical).
std::string gdalName(const std::string& path, const std::optional<ArchivePath>& archive) {
    if (!archive) return path;
    const std::string container =
        archive->braced ? "{" + archive->container + "}" : archive->container;
    return archive->prefix + container + (archive->member.empty() ? "" : "/" + archive->member);
}

/// What the server says of a network file's version: "ETag=...;Last-Modified=..."
/// from its HTTP headers (either may be absent).
std::string serverVersion(const std::string& path) {
    char** headers = VSIGetFileMetadata(path.c_str(), "HEADERS", nullptr);
    std::string version;
    for (const char* key : {"ETag", "Last-Modified"})
        if (const char* value = CSLFetchNameValue(headers, key))
            version += std::string(version.empty() ? "" : ";") + key + "=" + value;
    CSLDestroy(headers);
    return version;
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

    /// Adds a file of one of GDAL's virtual file systems, named as GDAL takes it: an
    /// archive member by its container (a local file, checked before GDAL opens it,
    /// or itself virtual) and its own size and time; a network file by its size,
    /// time, ETag and Last-Modified; anything else (/vsimem/, ...) by size and time.
    /// A relative container is taken relative to `base`. `parent` empty: a source,
    /// which must exist; a missing member of `parent` only counts as missing.
    /// Returns the name it is recorded under (its container made canonical).
    Result<std::string> addVirtual(const std::string& path, const fs::path& base, int depth,
                                   const std::string& parent) {
        using R = Result<std::string>;
        const std::optional<ArchivePath> archive = splitArchive(path, base);
        if (archive && !isGdalVirtualPath(archive->container)) {
            // GDAL would read a FIFO or device here and block: stat(2) first.
            struct stat st {};
            if (::stat(archive->container.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
                return R::failure(path + ": its archive " + archive->container +
                                  (S_ISDIR(st.st_mode)
                                       ? std::string(" is a directory")
                                       : " is not a regular file (a pipe, socket or device)"));
        }
        const std::string name = gdalName(path, archive);
        VSIStatBufL st{};
        if (VSIStatExL(name.c_str(), &st,
                       VSI_STAT_EXISTS_FLAG | VSI_STAT_NATURE_FLAG | VSI_STAT_SIZE_FLAG) != 0) {
            if (parent.empty())
                return R::failure(
                    path + ": no such file" +
                    (isNetworkPath(path) ? " (or its server cannot be reached)" : ""));
            if (seen.insert(name).second) fp.text += name + "\tmissing\n";
            return R(name);
        }
        if (VSI_ISDIR(st.st_mode))
            return R::failure(path + (parent.empty()
                                          ? ": is a directory; pass the DEM files it holds"
                                          : ": is a directory, named as a member of " + parent));
        if (!seen.insert(name).second) return R(name);
        if (archive && isGdalVirtualPath(archive->container)) {
            if (auto ok = addVirtual(archive->container, base, depth, path); !ok)
                return R::failure(ok.error());
        } else if (archive) {
            if (auto ok = addFile(archive->container, depth, path); !ok)
                return R::failure(ok.error());
        }
        fp.text += name + "\t" + std::to_string((long long)st.st_size) + "\t" +
                   std::to_string((long long)st.st_mtime) +
                   (isNetworkPath(name) ? "\t" + serverVersion(name) : std::string()) + "\n";
        return R(name);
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
            if (isGdalVirtualPath(name)) {
                if (auto ok = addVirtual(name, vrt.parent_path(), depth + 1, vrt.string()); !ok)
                    return Status::failure(ok.error());
                continue;
            }
            fs::path member =
                name.rfind("vrt://", 0) == 0 ? name.substr(6, name.find('?') - 6) : name;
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
        if (isGdalVirtualPath(file)) {
            auto name = walker.addVirtual(file, {}, 0, {});
            if (!name) return R::failure(name.error());
            fp.canonicalPaths.push_back(std::move(name).value());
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
