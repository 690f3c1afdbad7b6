#include <terracast/io/InputPaths.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string_view>

#include <glob.h>
#include <sys/stat.h>

#include <terracast/io/InputFile.h>

#include "IoSupport.h"

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

std::string extensionList() {
    std::string text;
    for (const char* ext : kRasterExtensions) text += std::string(text.empty() ? "" : " ") + ext;
    return text;
}

/// A directory's raster files, sorted by name.
Status addDirectory(const std::string& dir, std::vector<std::string>& out) {
    std::error_code ec;
    std::vector<std::string> found;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        std::error_code typeError;
        if (hasRasterExtension(it->path().filename().string()) && !it->is_directory(typeError))
            found.push_back(it->path().string());
    }
    if (ec) return Status::failure(dir + ": cannot list the directory: " + ec.message());
    if (found.empty())
        return Status::failure(dir + ": is a directory that holds no raster files (" +
                               extensionList() + ")");
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
    return success();
}

/// The files glob(3) matches, sorted (glob's order).
Status addGlob(const std::string& pattern, std::vector<std::string>& out) {
    glob_t matches{};
    const int rc = ::glob(pattern.c_str(), 0, nullptr, &matches);
    if (rc == 0) out.insert(out.end(), matches.gl_pathv, matches.gl_pathv + matches.gl_pathc);
    ::globfree(&matches);
    if (rc == GLOB_NOMATCH) return Status::failure(pattern + ": no file matches it");
    if (rc != 0) return Status::failure(pattern + ": cannot expand the pattern (a read error)");
    return success();
}

Status addInput(const std::string& input, std::vector<std::string>& out) {
    struct stat st {};
    if (!isGdalVirtualPath(input)) {
        if (::stat(input.c_str(), &st) == 0) {
            if (S_ISDIR(st.st_mode)) return addDirectory(input, out);
        } else if (input.find_first_of("*?[") != std::string::npos &&
                   ::lstat(input.c_str(), &st) != 0) {  // nothing, not even a link, has the name
            return addGlob(input, out);
        }
    }
    out.push_back(input);
    return success();
}

Status addFileList(const std::string& list, std::vector<std::string>& out) {
    auto text = readTextInput(list, "a file list");
    if (!text) return Status::failure(text.error());
    if (text->find('\0') != std::string::npos)
        return Status::failure(list + ": holds NUL bytes, not a list of paths");
    const fs::path dir = fs::path(list).parent_path();
    const std::size_t before = out.size();
    std::size_t lineNumber = 0;
    for (std::size_t at = 0; at < text->size();) {
        const std::size_t end = std::min(text->find('\n', at), text->size());
        std::string_view line(text->data() + at, end - at);
        at = end + 1;
        ++lineNumber;
        while (!line.empty() && std::isspace(static_cast<unsigned char>(line.front())))
            line.remove_prefix(1);
        while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
            line.remove_suffix(1);
        if (line.empty() || line.front() == '#') continue;
        std::string path(line);
        if (!isGdalVirtualPath(path) && fs::path(path).is_relative()) path = (dir / path).string();
        if (auto ok = addInput(path, out); !ok)
            return Status::failure(list + ":" + std::to_string(lineNumber) + ": " + ok.error());
    }
    if (out.size() == before)
        return Status::failure(list + ": names no files (only blank lines and # comments)");
    return success();
}

}  // namespace

bool hasRasterExtension(std::string_view name) {
    return std::any_of(std::begin(kRasterExtensions), std::end(kRasterExtensions),
                       [&](const char* ext) { return detail::endsWithNoCase(name, ext); });
}

Result<std::vector<std::string>> expandInputs(const std::vector<std::string>& inputs,
                                              const std::string& fileList) {
    using R = Result<std::vector<std::string>>;
    std::vector<std::string> files;
    for (const auto& input : inputs)
        if (auto ok = addInput(input, files); !ok) return R::failure(ok.error());
    if (!fileList.empty())
        if (auto ok = addFileList(fileList, files); !ok) return R::failure(ok.error());
    return R(std::move(files));
}

}  // namespace terracast::io
