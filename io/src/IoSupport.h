#pragma once
// Small helpers shared by io's sources (not part of its API).

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include <ogr_spatialref.h>

#include <terracast/core/Result.h>
#include <terracast/io/StagedFile.h>

namespace terracast::io::detail {

/// Whether `s` ends with `suffix`, ignoring ASCII case (".HGT" ends with ".hgt").
inline bool endsWithNoCase(std::string_view s, std::string_view suffix) {
    return s.size() >= suffix.size() &&
           std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(), [](char a, char b) {
               return std::tolower(static_cast<unsigned char>(a)) ==
                      std::tolower(static_cast<unsigned char>(b));
           });
}

/// The CRS as one-line WKT2 (2019); empty when GDAL cannot export it.
std::string toWkt(const OGRSpatialReference& srs);

/// Re-opens a raster GDAL wrote into `staged` (finished) and reads its first and
/// last row of every band: a file cut short, or one GDAL could not finish, fails
/// with staged's "<target>: cannot write <what>: ..." message.
Status verifyGdalRaster(const StagedFile& staged, int width, int height, int bands);

/// Zero-filled anonymous memory whose pages cost nothing until written (mmap,
/// MAP_NORESERVE): a buffer sized from a header that lies is never touched past
/// the data that are really there. Move-only.
class AnonymousMemory {
  public:
    AnonymousMemory() = default;
    /// Nullopt-like empty object (data() == nullptr) when the address space is short.
    explicit AnonymousMemory(std::size_t bytes);
    AnonymousMemory(AnonymousMemory&& other) noexcept;
    AnonymousMemory& operator=(AnonymousMemory&& other) noexcept;
    ~AnonymousMemory();
    void* data() const { return _data; }
    std::size_t size() const { return _bytes; }

  private:
    void* _data = nullptr;
    std::size_t _bytes = 0;
};

}  // namespace terracast::io::detail
