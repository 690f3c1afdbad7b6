#pragma once
// Comparing two depth images of the same view, e.g. terracast against a peer.

#include <cstddef>
#include <vector>

namespace terracast {

/// How two per-pixel distance images (+inf for sky) agree.
struct DepthAgreement {
    std::size_t pixels = 0;
    std::size_t classMismatch = 0;  ///< hit in one, sky in the other
    std::size_t bothHit = 0;
    std::size_t distanceMismatch = 0;  ///< both hit, |Δt| > tolerance · t
    /// Fraction of pixels that agree: same class and, for hits, distance within tolerance.
    double fraction() const {
        return pixels ? double(pixels - classMismatch - distanceMismatch) / double(pixels) : 1.0;
    }
};

/// Compares `reference` and `other` pixel by pixel (the shorter length counts).
DepthAgreement compareDepths(const std::vector<float>& reference, const std::vector<float>& other,
                             double relativeTolerance = 1e-4);

}  // namespace terracast
