#include <terracast/core/ImageryLayer.h>

#include <cmath>

namespace terracast {

ImageryLayer::ImageryLayer(int width, int height, const std::uint8_t* rgba,
                           const glm::dmat2& xyFromSample, glm::dvec2 xyOffset)
    : _width(width),
      _height(height),
      _rgba(rgba),
      _xyFromSample(xyFromSample),
      _sampleFromXY(glm::inverse(xyFromSample)),
      _xyOffset(xyOffset) {}

std::optional<glm::vec4> ImageryLayer::bilinear(glm::dvec2 worldXY) const {
    if (!_rgba || _width <= 0 || _height <= 0) return std::nullopt;
    const glm::dvec2 s = sampleFromWorld(worldXY);
    if (!(s.x > -1.0 && s.y > -1.0 && s.x < double(_width) && s.y < double(_height)))
        return std::nullopt;
    const double fc = std::floor(s.x), fr = std::floor(s.y);
    const int c0 = int(fc), r0 = int(fr);
    const double u = s.x - fc, v = s.y - fr;
    const double weights[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
    const int cs[4] = {c0, c0 + 1, c0, c0 + 1};
    const int rs[4] = {r0, r0, r0 + 1, r0 + 1};
    glm::dvec3 premultiplied(0.0);
    double alpha = 0.0;
    for (int k = 0; k < 4; ++k) {
        if (cs[k] < 0 || rs[k] < 0 || cs[k] >= _width || rs[k] >= _height || weights[k] == 0.0)
            continue;
        const glm::u8vec4 p = at(cs[k], rs[k]);
        const double wa = weights[k] * double(p.w);
        premultiplied += wa * glm::dvec3(p.x, p.y, p.z);
        alpha += wa;
    }
    if (!(alpha > 0.0)) return std::nullopt;
    const glm::dvec3 rgb = premultiplied / alpha;  // 0..255
    return glm::vec4(float(rgb.x / 255.0), float(rgb.y / 255.0), float(rgb.z / 255.0),
                     float(alpha / 255.0));
}

}  // namespace terracast
