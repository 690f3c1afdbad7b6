#pragma once

#include <glm/glm.hpp>

namespace terracast {

/// The affine map between grid space and the world frame.
///
/// Grid space: x = sample column i, y = sample row j (so sample (i, j) sits at
/// (i, j)), z = height in the DEM's unit before exaggeration.
/// World frame (DESIGN.md): x east, y north, z up, in metres relative to an origin
/// near the DEM's centre; z = height × exaggeration.
///
/// worldXY = xyFromGrid · (i, j) + xyOffset;  worldZ = h · exaggeration.
/// Ray distances are the same in both spaces when grid-space directions are mapped
/// (not normalised): a world ray o + t·d maps to o' + t·d'.
struct GridFrame {
    glm::dmat2 xyFromGrid{1.0};
    glm::dvec2 xyOffset{0.0};
    double exaggeration = 1.0;

    glm::dvec3 worldFromGrid(glm::dvec3 g) const {
        const glm::dvec2 xy = xyFromGrid * glm::dvec2(g.x, g.y) + xyOffset;
        return {xy.x, xy.y, g.z * exaggeration};
    }
    glm::dvec3 gridFromWorld(glm::dvec3 w) const {
        const glm::dvec2 ij = glm::inverse(xyFromGrid) * (glm::dvec2(w.x, w.y) - xyOffset);
        return {ij.x, ij.y, w.z / exaggeration};
    }
    /// Maps a direction (no translation).
    glm::dvec3 gridDirFromWorld(glm::dvec3 d) const {
        const glm::dvec2 ij = glm::inverse(xyFromGrid) * glm::dvec2(d.x, d.y);
        return {ij.x, ij.y, d.z / exaggeration};
    }
    glm::dvec3 worldDirFromGrid(glm::dvec3 d) const {
        const glm::dvec2 xy = xyFromGrid * glm::dvec2(d.x, d.y);
        return {xy.x, xy.y, d.z * exaggeration};
    }
};

}  // namespace terracast
