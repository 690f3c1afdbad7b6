#pragma once

#include <terracast/core/GridFrame.h>
#include <terracast/core/HeightField.h>
#include <terracast/core/MinMaxPyramid.h>

namespace terracast {

/// What the ray caster needs of a dataset: samples, their pyramid and the map to
/// the world frame. A view; the memory belongs to a cache mapping or owned grids.
struct Terrain {
    HeightField heights;
    MinMaxPyramid pyramid;
    GridFrame frame;
};

}  // namespace terracast
