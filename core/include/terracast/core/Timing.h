#pragma once
// Wall-clock (and thread CPU) timing of stages (frames, casts, preparation), in one
// place: times are printed and benchmarked, never used to decide what is computed.

#include <chrono>
#include <ctime>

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

/// The calling thread's CPU time so far, in milliseconds (POSIX thread clock):
/// what a stage costs when other threads share the cores.
inline double threadCpuMs() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

}  // namespace terracast
