#pragma once
// The one set of size limits that the DEM loader, the cache writer and the cache
// reader (and every text input) share: whatever the loader accepts, the writer
// can write and the reader maps back.

#include <cstdint>
#include <string>

#include <terracast/core/Result.h>

namespace terracast::io {

/// Samples along one side of a DEM grid (GEBCO 15" is 86400 wide).
inline constexpr int kMaxGridSide = 1 << 20;
/// Samples of a DEM grid in all: 65536 x 65536 (16 GiB of float32).
inline constexpr std::uint64_t kMaxGridSamples = std::uint64_t(65536) * 65536;
/// Bytes of a DEM cache file: the samples of the largest grid with its tile
/// padding, the pyramid (under 1/3 of the samples at 1x1 tiles), header and
/// checksums, with room to spare.
inline constexpr std::uint64_t kMaxCacheBytes = std::uint64_t(24) << 30;
/// Bytes of a cache header (CRS WKT, fingerprint of up to thousands of sources).
inline constexpr std::uint64_t kMaxCacheHeaderBytes = std::uint64_t(64) << 20;
/// Bytes of one text input: camera path JSON, --camera-file, --color-ramp, viewer
/// scripts, load-camera.
inline constexpr std::uint64_t kMaxTextInputBytes = std::uint64_t(16) << 20;
/// Bytes of a VRT read for its member list (a mosaic of 100 000 tiles fits).
inline constexpr std::uint64_t kMaxVrtBytes = std::uint64_t(256) << 20;

/// Checks a grid size against kMaxGridSide and kMaxGridSamples (and at least 2x2).
/// The message, after `name: `, says which limit a size breaks.
Status checkGridSize(const std::string& name, std::int64_t width, std::int64_t height);

}  // namespace terracast::io
