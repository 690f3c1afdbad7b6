#pragma once
// GL tests need a context: on a machine without one they FAIL, unless the
// environment says TERRACAST_NO_GL=1 (then they pass with a loud warning).

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include <catch2/catch.hpp>

#include <terracast/gpu/GlContext.h>

namespace terracast::test {

inline bool glDisabledByEnvironment() {
    const char* v = std::getenv("TERRACAST_NO_GL");
    return v && std::strcmp(v, "1") == 0;
}

/// A headless context current on this thread, or null (after a warning) when
/// TERRACAST_NO_GL=1. Fails the test if creation fails otherwise.
inline std::unique_ptr<gpu::GlContext> headlessContextOrSkip() {
    if (glDisabledByEnvironment()) {
        WARN("SKIPPED: TERRACAST_NO_GL=1");
        std::fprintf(stderr, "SKIPPED: GL test (TERRACAST_NO_GL=1)\n");
        return nullptr;
    }
    auto ctx = gpu::GlContext::createHeadless();
    INFO((ctx ? ctx.value()->info().summary() : ctx.error()));
    REQUIRE(ctx.ok());
    REQUIRE(ctx.value()->makeCurrent().ok());
    return std::move(ctx.value());
}

}  // namespace terracast::test
