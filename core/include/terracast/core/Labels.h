#pragma once
// Labels of points in a view (issue 14's --labels, --peaks): which points the camera
// actually sees (a line of sight to each over the exact surface, Visibility.h), and
// where their labels go so that none overlaps another.

#include <cstddef>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/Visibility.h>
#include <terracast/core/World.h>

namespace terracast {

/// A point the camera sees.
struct SeenPoint {
    std::size_t index = 0;      ///< into the points given
    glm::dvec2 pixel{0.0};
    double distanceMeters = 0;  ///< from the camera, straight
};

/// The points (world positions on the surface) that lie inside the image
/// (imagePointFromWorld) and that
/// the camera sees: the sight line from the camera to each, raised by `liftMeters`
/// over the surface, is clear (a summit behind a ridge is not seen), in the order
/// given. The terrain's exaggeration is the render's: the test is made in the world
/// that is drawn.
std::vector<SeenPoint> pointsInView(const Terrain& terrain, const HoleTiles& holes,
                                    const World& world, const Camera& camera,
                                    const std::vector<glm::dvec3>& points, double liftMeters = 2.0);

/// A label to place: its point in the image and the size of its text.
struct LabelRequest {
    std::size_t index = 0;  ///< the caller's
    glm::dvec2 anchor{0.0};
    int textWidth = 0, textHeight = 0;
};

/// A placed label: its text box (pixels, [x0, x1) × [y0, y1)) above its anchor, a
/// vertical leader line from the box's bottom down to the anchor.
struct LabelBox {
    std::size_t index = 0;
    glm::dvec2 anchor{0.0};
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// Places labels most important first (the order given): each goes above its anchor
/// at the shortest leader length for which its box and leader overlap no label placed
/// before, stay inside the image and cover no other anchor; a label that fits nowhere
/// is left out.
std::vector<LabelBox> placeLabels(const std::vector<LabelRequest>& requests, int width,
                                  int height, int padding = 3);

}  // namespace terracast
