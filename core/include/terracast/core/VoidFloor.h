#pragma once
// The void floor (README "Holes"): a ray that finds no terrain because it went
// through a hole of the DEM shows the void colour, not the sky. It meets the
// floor, a surface at the dataset's lowest height over the grid's extent; where
// it meets none there, it is sky. Colour only: hits, picks and exports never see
// the floor.

#include <glm/glm.hpp>

#include <terracast/core/HeightField.h>
#include <terracast/core/RayCaster.h>

namespace terracast {

class Globe;

/// Flat Earth: world metres along grid ray `ray` (its parameter) to the plane at
/// grid height `floorHeight` (DEM unit), when it meets it inside the grid's
/// extent of `heights`, else NaN.
float flatVoidFloorMeters(const HeightField& heights, const GridRay& ray, double floorHeight);

/// Round Earth: metres along the straight ray from ECEF `origin` along unit `dir`
/// to the ellipsoid raised by `floorHeightMeters` (exaggerated world metres; the
/// raised ellipsoid's semi-axes are a + h and b + h, within h·f of the true
/// offset surface), when it meets it inside `globe`'s grid, else NaN.
float roundVoidFloorMeters(const Globe& globe, glm::dvec3 origin, glm::dvec3 dir,
                           double floorHeightMeters);

}  // namespace terracast
