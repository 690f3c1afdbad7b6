#pragma once
// render --viewshed-from: what an observer sees, tinted into a rendered view (issue
// 14). Each pixel's surface point gets the sight line from the observer
// (Visibility.h), on any camera.

#include <cstdint>

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/Shading.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast {

struct ViewshedTintStats {
    std::uint64_t pixels = 0;   ///< terrain pixels tested
    std::uint64_t visible = 0;  ///< of them, seen by the observer
};

/// Tints `image` (shaded from `hits` through `camera`): terrain the observer at
/// `observer` sees is warmed towards amber, what it does not see is dimmed; sky is
/// left alone. `real` is the terrain with exaggeration 1 and `realWorld` its world
/// (sight lines are real geometry even when the view is exaggerated); `viewTerrain`
/// is the one the hits were cast over.
ViewshedTintStats tintViewshed(RgbImage& image, const Terrain& viewTerrain, const Camera& camera,
                               const HitBuffer& hits, const Terrain& real,
                               const World& realWorld, glm::dvec3 observer);

}  // namespace terracast
