// libFuzzer target: gdaldem colour-ramp text (ColorRamp::parse), then colours at
// ordinary and extreme heights.

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include <terracast/core/Shading.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    for (const auto& [lo, hi] : {std::pair{0.0, 1000.0}, std::pair{-1e30, 1e30}}) {
        std::string error;
        const auto ramp = terracast::ColorRamp::parse(text, lo, hi, error);
        if (!ramp) {
            if (error.empty()) __builtin_trap();  // a failure always says why
            continue;
        }
        for (double h : {lo, hi, 0.5 * (lo + hi), -kInf, kInf, std::nan(""), -1e300, 1e300}) {
            const glm::vec3 c = ramp->colorAt(h);
            if (!(c.x >= 0.0f && c.x <= 1.0f && c.y >= 0.0f && c.y <= 1.0f && c.z >= 0.0f &&
                  c.z <= 1.0f))
                __builtin_trap();  // colours stay in 0..1
        }
    }
    return 0;
}
