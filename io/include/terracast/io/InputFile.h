#pragma once
// Inputs that terracast reads itself: never a FIFO (which would block forever), a
// socket or a device (/dev/zero streams without end), and never more than a cap.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <terracast/core/Result.h>
#include <terracast/io/Limits.h>
#include <terracast/io/UniqueFd.h>

namespace terracast::io {

/// Whether `path` names a file of one of GDAL's virtual file systems (`/vsizip/`,
/// `/vsicurl/`, `/vsis3/`, `/vsimem/`, ...): only GDAL can read it; DEM and imagery
/// sources may be such paths, the inputs below may not.
bool isGdalVirtualPath(std::string_view path);

/// Checks with stat(2) alone (following links) that `path` is an existing regular
/// file. `what` names the input in the message ("a camera path file"):
/// "<path>: no such file", "<path>: is a directory, not <what>",
/// "<path>: is not a regular file (a pipe, socket or device)", and for a GDAL
/// virtual path "<path>: <what> must be a local file, not a GDAL virtual path".
Status checkRegularInput(const std::filesystem::path& path, const std::string& what);

/// Opens a regular file for reading: checkRegularInput, then open(2) with O_NONBLOCK
/// (a FIFO swapped in meanwhile does not block the open) and fstat(2) of what was
/// opened; the descriptor is returned blocking. Errors as checkRegularInput, or
/// "<path>: cannot read <what>: <why>".
Result<UniqueFd> openRegularInput(const std::filesystem::path& path, const std::string& what);

/// Reads a whole text input (camera path, camera file, colour ramp, viewer script)
/// of at most `maxBytes`: openRegularInput, then "<path>: is N bytes, over the M-byte
/// limit for <what>" when it is larger (or grows while read).
Result<std::string> readTextInput(const std::filesystem::path& path, const std::string& what,
                                  std::uint64_t maxBytes = kMaxTextInputBytes);

}  // namespace terracast::io
