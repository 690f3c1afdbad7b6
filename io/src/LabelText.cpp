#include <terracast/io/LabelText.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "ImageBackend.h"

namespace terracast::io {

Result<LabelFont> defaultLabelFont(int sizePx) {
    static const char* const kCandidates[] = {
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
    };
    for (const char* path : kCandidates) {
        std::error_code ec;
        if (std::filesystem::is_regular_file(path, ec))
            return LabelFont{path, std::clamp(sizePx, 6, 200)};
    }
    return Result<LabelFont>::failure(
        "labels: the font DejaVuSans.ttf is not installed (Debian: apt install fonts-dejavu-core)");
}

glm::ivec2 labelTextSize(const LabelFont& font, const std::string& text) {
    if (text.empty()) return {0, 0};
    const auto backend = detail::imageBackend();
    if (!backend) return {0, 0};  // drawLabels says why
    const auto box = backend.value()->textBox(text, font.sizePx, font.path);
    if (!box) return {0, 0};
    return {box->xEnd - box->xBegin, box->yEnd - box->yBegin};
}

Status drawLabels(RgbImage& image, const std::vector<LabelBox>& boxes,
                  const std::vector<std::string>& texts, const LabelFont& font, int padding) {
    if (boxes.empty()) return success();
    const auto backend = detail::imageBackend();
    if (!backend) return Status::failure("labels: " + backend.error());
    auto blend = [&](int x, int y, float r, float g, float b, float a) {
        if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
        std::uint8_t* c = &image.rgb[(std::size_t(y) * std::size_t(image.width) + std::size_t(x)) * 3];
        c[0] = std::uint8_t((1 - a) * c[0] + a * r);
        c[1] = std::uint8_t((1 - a) * c[1] + a * g);
        c[2] = std::uint8_t((1 - a) * c[2] + a * b);
    };
    const float white[3] = {1.0f, 1.0f, 1.0f};
    for (const LabelBox& box : boxes) {
        for (int y = box.y0; y < box.y1; ++y)
            for (int x = box.x0; x < box.x1; ++x) blend(x, y, 20, 20, 20, 0.62f);
        const int ax = int(box.anchor.x), ay = int(box.anchor.y);
        for (int y = box.y1; y < ay; ++y) {
            blend(ax - 1, y, 20, 20, 20, 0.5f);
            blend(ax, y, 255, 255, 255, 0.95f);
            blend(ax + 1, y, 20, 20, 20, 0.5f);
        }
        for (int dy = -2; dy <= 2; ++dy)
            for (int dx = -2; dx <= 2; ++dx)
                if (dx * dx + dy * dy <= 4)
                    blend(ax + dx, ay + dy, 255, 255, 255, dx * dx + dy * dy <= 1 ? 1.0f : 0.6f);
        const std::string& text = texts.at(box.index);
        const auto size = backend.value()->textBox(text, font.sizePx, font.path);
        if (!size)
            return Status::failure("labels: " + font.path + ": cannot render text '" + text + "'");
        // The box is relative to the baseline's left end: place its top-left inside.
        const int x = box.x0 + padding - size->xBegin, y = box.y0 + padding - size->yBegin;
        const auto drawn = backend.value()->renderText(image.rgb.data(), image.width, image.height,
                                                       x, y, text, font.sizePx, font.path, white);
        if (!drawn.ok) return Status::failure("labels: " + font.path + ": " + drawn.error);
    }
    return success();
}

Status drawMeasureMarkers(RgbImage& image, const std::vector<std::optional<glm::dvec2>>& points,
                          const LabelFont& font) {
    if (points.empty()) return success();
    auto put = [&](int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
        if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
        std::uint8_t* c = &image.rgb[(std::size_t(y) * std::size_t(image.width) + std::size_t(x)) * 3];
        c[0] = r, c[1] = g, c[2] = b;
    };
    for (std::size_t k = 1; k < points.size(); ++k) {
        if (!points[k - 1] || !points[k]) continue;
        const glm::dvec2 a = *points[k - 1], b = *points[k];
        const int steps = int(std::ceil(std::max(std::abs(b.x - a.x), std::abs(b.y - a.y)))) + 1;
        for (int s = 0; s <= steps; ++s) {
            const glm::dvec2 p = a + (b - a) * (double(s) / steps);
            for (int d = 0; d <= 1; ++d)
                for (int e = 0; e <= 1; ++e)
                    put(int(std::floor(p.x)) + d, int(std::floor(p.y)) + e, 255, 220, 40);
        }
    }
    const auto backend = detail::imageBackend();
    if (!backend) return Status::failure("markers: " + backend.error());
    const float white[3] = {1.0f, 1.0f, 1.0f};
    for (std::size_t k = 0; k < points.size(); ++k) {
        if (!points[k]) continue;
        const int cx = int(std::floor(points[k]->x)), cy = int(std::floor(points[k]->y));
        for (int dy = -6; dy <= 6; ++dy)
            for (int dx = -6; dx <= 6; ++dx) {
                const int r2 = dx * dx + dy * dy;
                if (r2 <= 25)
                    put(cx + dx, cy + dy, 230, 40, 40);
                else if (r2 <= 42)
                    put(cx + dx, cy + dy, 255, 255, 255);
            }
        const std::string text = std::to_string(k + 1);
        const auto size = backend.value()->textBox(text, font.sizePx, font.path);
        if (!size)
            return Status::failure("markers: " + font.path + ": cannot render text '" + text + "'");
        const auto drawn = backend.value()->renderText(image.rgb.data(), image.width, image.height,
                                                       cx + 8 - size->xBegin, cy - 8 - size->yEnd,
                                                       text, font.sizePx, font.path, white);
        if (!drawn.ok) return Status::failure("markers: " + font.path + ": " + drawn.error);
    }
    return success();
}

}  // namespace terracast::io
