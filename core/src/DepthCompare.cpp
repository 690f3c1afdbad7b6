#include <terracast/core/DepthCompare.h>

#include <algorithm>
#include <cmath>

namespace terracast {

DepthAgreement compareDepths(const std::vector<float>& reference, const std::vector<float>& other,
                             double relativeTolerance) {
    DepthAgreement a;
    a.pixels = std::min(reference.size(), other.size());
    for (std::size_t k = 0; k < a.pixels; ++k) {
        const bool hitA = std::isfinite(reference[k]), hitB = std::isfinite(other[k]);
        if (hitA != hitB) {
            ++a.classMismatch;
            continue;
        }
        if (!hitA) continue;
        ++a.bothHit;
        if (std::abs(double(reference[k]) - double(other[k])) >
            relativeTolerance * std::max(double(reference[k]), 1e-9))
            ++a.distanceMismatch;
    }
    return a;
}

}  // namespace terracast
