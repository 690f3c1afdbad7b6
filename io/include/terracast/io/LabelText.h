#pragma once
// Label text in rendered views (issue 14's --labels, --peaks): measured and drawn
// with OpenImageIO's text rendering (FreeType) in a Debian font.

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Labels.h>
#include <terracast/core/Result.h>
#include <terracast/core/Shading.h>

namespace terracast::io {

struct LabelFont {
    std::string path;  ///< a TrueType file
    int sizePx = 14;
};

/// DejaVu Sans (Debian's fonts-dejavu-core) at `sizePx`, or an error naming the
/// package to install.
Result<LabelFont> defaultLabelFont(int sizePx);

/// The text's box in the font: width and height in pixels (0, 0 for empty text, or
/// when OpenImageIO's module cannot load: drawLabels then says why).
glm::ivec2 labelTextSize(const LabelFont& font, const std::string& text);

/// Draws each placed label: a translucent dark box, its text in white, a leader line
/// from the box down to its anchor and a dot there. texts[box.index] is its text.
Status drawLabels(RgbImage& image, const std::vector<LabelBox>& boxes,
                  const std::vector<std::string>& texts, const LabelFont& font, int padding = 3);

/// Draws measured points as the viewer shows them: legs between consecutive
/// points both shown (yellow, 2 px), each shown point a red disc with a white ring
/// and its number (1-based) beside it. points[k] is point k's pixel, or nullopt
/// where it is hidden or off the image.
Status drawMeasureMarkers(RgbImage& image, const std::vector<std::optional<glm::dvec2>>& points,
                          const LabelFont& font);

}  // namespace terracast::io
