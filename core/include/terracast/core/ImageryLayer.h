#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include <glm/glm.hpp>
#include <glm/gtc/type_precision.hpp>

namespace terracast {

/// Read-only view of an RGBA8 image on a regular grid of the world frame, e.g. a
/// satellite image warped to the DEM's CRS (io::DrapedImagery). Samples are stored
/// row-major (row 0 first), 4 bytes per sample (R, G, B, A; A = 0 transparent).
///
/// Pixel-centre convention, as for the DEM's surface (DESIGN.md): sample (c, r) is
/// the centre of image pixel (c + ½, r + ½) and sits at world
/// xy = xyFromSample · (c, r) + xyOffset (world metres, see GridFrame). The view
/// does not own its memory: it points into a memory-mapped cache or owned pixels.
class ImageryLayer {
  public:
    ImageryLayer() = default;
    /// @attention `rgba` must hold 4 · width · height bytes; xyFromSample invertible.
    ImageryLayer(int width, int height, const std::uint8_t* rgba, const glm::dmat2& xyFromSample,
                 glm::dvec2 xyOffset);

    int width() const { return _width; }
    int height() const { return _height; }
    const std::uint8_t* data() const { return _rgba; }
    const glm::dmat2& xyFromSample() const { return _xyFromSample; }
    glm::dvec2 xyOffset() const { return _xyOffset; }

    /// Sample (c, r) as 0..255 values. @attention 0 <= c < width, 0 <= r < height.
    glm::u8vec4 at(int c, int r) const {
        const std::uint8_t* p = _rgba + 4 * (std::size_t(r) * std::size_t(_width) + std::size_t(c));
        return glm::u8vec4(p[0], p[1], p[2], p[3]);
    }
    /// Image sample coordinates (c, r) of a world position (fractional).
    glm::dvec2 sampleFromWorld(glm::dvec2 worldXY) const {
        return _sampleFromXY * (worldXY - _xyOffset);
    }

    /// Bilinear sample at a world position, alpha-weighted: colours are interpolated
    /// premultiplied by alpha, so transparent samples do not bleed into opaque ones.
    /// Samples outside the image count as transparent. Returns (R, G, B, A) in 0..1
    /// (colour not premultiplied), or nullopt where the interpolated alpha is 0.
    std::optional<glm::vec4> bilinear(glm::dvec2 worldXY) const;

  private:
    int _width = 0;
    int _height = 0;
    const std::uint8_t* _rgba = nullptr;
    glm::dmat2 _xyFromSample{1.0};
    glm::dmat2 _sampleFromXY{1.0};
    glm::dvec2 _xyOffset{0.0};
};

}  // namespace terracast
