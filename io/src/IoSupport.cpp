#include "IoSupport.h"

#include <unistd.h>

#include <cpl_conv.h>

namespace terracast::io::detail {

namespace fs = std::filesystem;

std::string toWkt(const OGRSpatialReference& srs) {
    char* wkt = nullptr;
    const char* const options[] = {"FORMAT=WKT2_2019", "MULTILINE=NO", nullptr};
    srs.exportToWkt(&wkt, options);
    std::string out = wkt ? wkt : "";
    CPLFree(wkt);
    return out;
}

Status moveIntoPlace(const fs::path& tmp, const fs::path& path, const std::string& what) {
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (!ec) return success();
    std::error_code ignored;
    fs::remove(tmp, ignored);
    return Status::failure(path.string() + ": cannot write " + what + ": " + ec.message());
}

Status checkWritableFile(const fs::path& path) {
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return Status::failure(path.string() + ": directory " + dir.string() + " does not exist");
    if (fs::is_directory(path, ec)) return Status::failure(path.string() + ": is a directory");
    if (::access(dir.c_str(), W_OK) != 0)
        return Status::failure(path.string() + ": directory " + dir.string() + " is not writable");
    return success();
}

}  // namespace terracast::io::detail
