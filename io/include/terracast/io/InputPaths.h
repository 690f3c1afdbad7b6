#pragma once
// The DEM files that command-line inputs name: files, directories of tiles, quoted
// glob patterns and --file-list files, for lists of tiles too long for a shell.

#include <string>
#include <string_view>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io {

/// The names of the raster files terracast is used with: what a directory given as
/// an input contributes, and which member of a .zip is opened (Mosaic.h).
inline constexpr const char* kRasterExtensions[] = {
    ".tif", ".tiff", ".hgt", ".hgt.zip", ".dt0", ".dt1", ".dt2", ".vrt", ".img", ".asc", ".dem"};

/// Whether `name` ends in one of kRasterExtensions, in any case.
bool hasRasterExtension(std::string_view name);

/// The files that `inputs` (as given on the command line, in order) and then the
/// lines of `fileList` (none when empty) name. Each input is
/// - an existing file, or a GDAL virtual path (/vsizip/..., /vsicurl/...): itself;
/// - a directory: its entries with a kRasterExtensions ending that are not
///   directories, sorted by name, not recursive ("DIR: holds no raster files (...)"
///   when there are none);
/// - otherwise, when it holds `*`, `?` or `[`: the files glob(3) matches, sorted
///   ("PATTERN: no file matches it" when none does);
/// - anything else: itself (a missing file is the dataset's error to report).
/// A file list is a text file (openRegularInput's rules, at most kMaxTextInputBytes)
/// of one input per line, each expanded as above; blank lines and lines starting
/// with `#` are ignored, spaces around a line trimmed, and relative paths taken
/// relative to the list's directory. Errors: the list's own ("LIST: no such
/// file"), "LIST: names no files (only blank lines and # comments)", "LIST: holds
/// NUL bytes, not a list of paths", and "LIST:N: ..." for an input on line N that
/// does not expand. Succeeds with an empty list only when both are empty.
Result<std::vector<std::string>> expandInputs(const std::vector<std::string>& inputs,
                                              const std::string& fileList = {});

}  // namespace terracast::io
