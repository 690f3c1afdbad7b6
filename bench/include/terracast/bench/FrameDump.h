#pragma once
// A frame of `terracast bench --dump-frames DIR`, replayed by terracast_castcost
// without GDAL or GL: written and read here, in one place.
//
//   DIR/NAME.json       {"cache": the DEM cache file, "frame": {"xy_from_grid": [4],
//                       "xy_offset": [2], "exaggeration"}, "camera": {"position",
//                       "forward", "right", "up": [3], "fov_y_deg", "width", "height"}}
//   DIR/NAME.start.f32  the GPU pass's start distances, row-major float32 (optional)

#include <string>
#include <vector>

#include <terracast/core/Camera.h>
#include <terracast/core/GridFrame.h>
#include <terracast/core/Result.h>

namespace terracast::bench {

/// What castcost needs to cast a frame again: the cache to map, its map frame (flat
/// Earth), the camera and, for the raster modes, the start distances.
struct FrameDump {
    std::string cachePath;
    GridFrame frame;
    Camera camera;
    std::vector<float> startDistance;  ///< empty: none dumped
};

/// Writes DIR/NAME.json and, when the dump has start distances, DIR/NAME.start.f32,
/// both or neither (io::OutputSet). Fails naming the file.
Status writeFrameDump(const std::string& dir, const std::string& name, const FrameDump& dump);

/// Reads DIR/NAME.json and, with `withStartDistances`, DIR/NAME.start.f32 (width ×
/// height floats). Fails naming the file: missing, not the dump's JSON, short.
Result<FrameDump> readFrameDump(const std::string& dir, const std::string& name,
                                bool withStartDistances);

}  // namespace terracast::bench
