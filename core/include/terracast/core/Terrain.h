#pragma once

#include <terracast/core/GridFrame.h>
#include <terracast/core/HeightField.h>
#include <terracast/core/MinMaxPyramid.h>

namespace terracast {

class Globe;

/// What the ray caster needs of a dataset: samples, their pyramid and the map to
/// the world frame. A view; the memory belongs to a cache mapping or owned grids.
///
/// Two Earth models (DESIGN.md): with `globe` null the world frame is the flat map
/// frame `frame` (--earth flat); with a globe it is ECEF on WGS84 and rays are
/// curves (EarthRays.h). `frame` is the grid's map frame in both: imagery and the
/// ortho grid are placed in it.
struct Terrain {
    HeightField heights;
    MinMaxPyramid pyramid;
    GridFrame frame;
    const Globe* globe = nullptr;  ///< round Earth; the Globe outlives the view
    double refraction = 0.0;       ///< round Earth: the refraction coefficient k
    bool round() const { return globe != nullptr; }
};

}  // namespace terracast
