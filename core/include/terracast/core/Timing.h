#pragma once
// Wall-clock timing of stages (frames, casts, preparation), in one place: times
// are printed and benchmarked, never used to decide what is computed.

#include <chrono>

namespace terracast {

using SteadyClock = std::chrono::steady_clock;

/// Seconds from `start` until now.
inline double secondsSince(SteadyClock::time_point start) {
    return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

/// Milliseconds from `start` until now.
inline double msSince(SteadyClock::time_point start) {
    return std::chrono::duration<double, std::milli>(SteadyClock::now() - start).count();
}

}  // namespace terracast
