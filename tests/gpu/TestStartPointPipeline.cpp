#include <algorithm>
#include <cstring>

#include <catch2/catch.hpp>

#include <terracast/core/FrameCast.h>
#include <terracast/gpu/DistancePass.h>
#include <terracast/gpu/StartPointPipeline.h>

#include "gpu/GlTestSupport.h"
#include "gpu/TerrainGen.h"

using namespace terracast;
using namespace terracast::gpu;

namespace {

Camera pathCamera(int k) {
    Camera c;
    const double a = 0.35 * k;
    c.position = glm::dvec3(900.0 * std::cos(a), 900.0 * std::sin(a), 1400.0 - 40.0 * k);
    c.forward = glm::normalize(glm::dvec3(-std::cos(a), -std::sin(a), -0.6));
    c.right = glm::normalize(glm::cross(c.forward, glm::dvec3(0, 0, 1)));
    c.up = glm::cross(c.right, c.forward);
    c.fovYDeg = 50.0 + 5.0 * (k % 3);
    c.width = k % 2 ? 64 : 97;
    c.height = k % 2 ? 48 : 31;
    return c;
}

}  // namespace

TEST_CASE(
    "StartPointPipeline: a camera path equals the same cameras one by one, in recycled buffers "
    "too") {
    if (test::glDisabledByEnvironment()) {
        WARN("SKIPPED: TERRACAST_NO_GL=1");
        return;
    }
    const auto gen =
        test::makeFbmTerrain(129, 129, 77, 0.05, 3, test::northUpFrame(129, 129, 15.0, 1.5));
    const Terrain terrain = gen.terrain();
    constexpr int kFrames = 12;

    std::vector<std::vector<float>> piped(kFrames);
    std::vector<const float*> recycled;  // the storage handed back
    int reused = 0;
    {
        auto pipeline = StartPointPipeline::create(terrain);
        INFO((pipeline ? pipeline.value()->contextSummary() : pipeline.error()));
        REQUIRE(pipeline.ok());
        StartPointPipeline& p = *pipeline.value();
        // As the app does: frame k+1 is requested before frame k is waited for.
        p.request(0, pathCamera(0));
        for (int k = 0; k < kFrames; ++k) {
            if (k + 1 < kFrames) p.request(std::uint64_t(k + 1), pathCamera(k + 1));
            auto f = p.wait(std::uint64_t(k));
            REQUIRE(f.ok());
            CHECK(f.value().frameIndex == std::uint64_t(k));
            CHECK(f.value().width == pathCamera(k).width);
            std::vector<float>& got = f.value().startDistance;
            for (const float* r : recycled) reused += got.data() == r;
            piped[std::size_t(k)] = got;
            // Every other frame's buffer goes back, filled with what no pass writes:
            // a later frame must overwrite all of it.
            if (k % 2 == 0) {
                std::fill(got.begin(), got.end(), -12345.0f);
                recycled.push_back(got.data());
                p.recycle(std::move(got));
            }
        }
        INFO(reused << " frames in recycled buffers");
        CHECK(reused >= kFrames / 2 - 2);
        CHECK(!p.wait(999).ok());       // never requested: an error value, no hang
        p.request(500, pathCamera(3));  // left pending: the destructor must not hang
    }

    auto ctx = test::headlessContextOrSkip();
    REQUIRE(ctx);
    auto pass = DistancePass::create(terrain);
    REQUIRE(pass.ok());
    for (int k = 0; k < kFrames; ++k) {
        const Camera cam = pathCamera(k);
        auto f = pass.value()->render(cam);
        REQUIRE(f.ok());
        INFO("frame " << k);
        const auto& one = f.value().startDistance;
        REQUIRE(one.size() == piped[std::size_t(k)].size());
        CHECK(std::memcmp(one.data(), piped[std::size_t(k)].data(), one.size() * sizeof(float)) ==
              0);
        // And the pipeline's buffer casts the reference image.
        CastOptions withStart;
        withStart.startDistance = piped[std::size_t(k)];
        const HitBuffer a = castFrame(terrain, cam, CastOptions{});
        const HitBuffer b = castFrame(terrain, cam, withStart);
        std::size_t differ = 0;
        for (std::size_t p = 0; p < a.hits.size(); ++p)
            if (std::memcmp(&a.hits[p].t, &b.hits[p].t, sizeof(float)) != 0 ||
                a.hits[p].i != b.hits[p].i || a.hits[p].j != b.hits[p].j ||
                a.hits[p].triangle != b.hits[p].triangle)
                ++differ;
        CHECK(differ == 0);
    }
    ctx->releaseCurrent();
}
