#pragma once
// Small helpers shared by io's sources (not part of its API).

#include <filesystem>
#include <string>

#include <ogr_spatialref.h>

#include <terracast/core/Result.h>

namespace terracast::io::detail {

/// The CRS as one-line WKT2 (2019); empty when GDAL cannot export it.
std::string toWkt(const OGRSpatialReference& srs);

/// Checks that `path` names a file that can be created: its directory exists and
/// is writable, and it is not itself a directory. The message names the path.
Status checkWritableFile(const std::filesystem::path& path);

/// Renames the finished temporary file `tmp` over `path`; on failure removes `tmp`
/// and says "<path>: cannot write <what>: <why the rename failed>".
Status moveIntoPlace(const std::filesystem::path& tmp, const std::filesystem::path& path,
                     const std::string& what);

}  // namespace terracast::io::detail
