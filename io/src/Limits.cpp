#include <terracast/io/Limits.h>

namespace terracast::io {

Status checkGridSize(const std::string& name, std::int64_t width, std::int64_t height) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    if (width < 2 || height < 2)
        return Status::failure(name + ": " + size + " samples; a DEM needs at least 2x2");
    if (width > kMaxGridSide || height > kMaxGridSide ||
        std::uint64_t(width) * std::uint64_t(height) > kMaxGridSamples)
        return Status::failure(name + ": " + size +
                               " samples is too large (at most 65536x65536 samples, 2^20 per "
                               "side)");
    return success();
}

}  // namespace terracast::io
