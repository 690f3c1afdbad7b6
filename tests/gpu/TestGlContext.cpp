#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <cstdlib>
#include <thread>

#include <catch2/catch.hpp>

#include <terracast/gpu/GlContext.h>
#include <terracast/gpu/GlError.h>

#include "gpu/GlTestSupport.h"

using namespace terracast;
using namespace terracast::gpu;

namespace {

/// Clears a 4×3 R32F framebuffer to `value` and reads one pixel back.
float clearAndRead(float value) {
    GLuint fbo = 0, rb = 0;
    glGenFramebuffers(1, &fbo);
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, 4, 3);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    const float c[4] = {value, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, c);
    float out = -1;
    glReadPixels(2, 1, 1, 1, GL_RED, GL_FLOAT, &out);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteRenderbuffers(1, &rb);
    glDeleteFramebuffers(1, &fbo);
    return out;
}

}  // namespace

TEST_CASE("GlContext: a headless OpenGL 3.3+ core context renders to an FBO") {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    const GlInfo& info = ctx->info();
    INFO(info.summary());
    CHECK((info.major > 3 || (info.major == 3 && info.minor >= 3)));
    CHECK(info.backend != GlBackend::GlfwWindow);
    CHECK(!info.renderer.empty());
    CHECK(clearAndRead(1234.5f) == 1234.5f);
    CHECK(clearAndRead(std::numeric_limits<float>::infinity()) ==
          std::numeric_limits<float>::infinity());
    CHECK(checkGlError("test").ok());
    ctx->releaseCurrent();
}

TEST_CASE("GlContext: GL errors become one-line Status values") {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    glEnable(GLenum(0x7fff));  // not a capability
    const Status st = checkGlError("bogus glEnable");
    REQUIRE(!st.ok());
    CHECK(st.error() == "bogus glEnable: GL_INVALID_ENUM");
    CHECK(checkGlError("after").ok());  // drained
    ctx->releaseCurrent();
}

TEST_CASE("GlContext: a context made on one thread works on a dedicated GL thread") {
    auto ctx = test::headlessContextOrSkip();
    if (!ctx) return;
    ctx->releaseCurrent();
    bool ok = false;
    float value = 0;
    std::thread gl([&] {
        ok = ctx->makeCurrent().ok();
        if (ok) value = clearAndRead(7.25f);
        ctx->releaseCurrent();
    });
    gl.join();
    CHECK(ok);
    CHECK(value == 7.25f);
}

TEST_CASE("GlContext: a debug context reports through KHR_debug") {
    if (test::glDisabledByEnvironment()) return;
    GlContextOptions options;
    options.debug = true;
    auto ctx = GlContext::createHeadless(options);
    REQUIRE(ctx.ok());
    const GlInfo& info = ctx.value()->info();
    INFO(info.summary());
    if (info.major > 4 || (info.major == 4 && info.minor >= 3)) CHECK(info.debug);
}

TEST_CASE("GlContext: two headless contexts live side by side") {
    auto a = test::headlessContextOrSkip();
    if (!a) return;
    auto b = GlContext::createHeadless();
    REQUIRE(b.ok());
    a.reset();  // destroying one must not break the other (shared EGL display)
    REQUIRE(b.value()->makeCurrent().ok());
    CHECK(clearAndRead(3.0f) == 3.0f);
    b.value()->releaseCurrent();
}

TEST_CASE("GlContext: a window without a display is an error value, not a crash") {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    auto win = GlContext::createWindow(64, 48, "terracast test");
    if ((!display || !*display) && (!wayland || !*wayland)) {
        REQUIRE(!win.ok());
        CHECK(!win.error().empty());
        CHECK(win.error().find('\n') == std::string::npos);
    } else if (win.ok()) {  // e.g. under xvfb-run
        REQUIRE(win.value()->window() != nullptr);
        REQUIRE(win.value()->makeCurrent().ok());
        CHECK(win.value()->info().backend == GlBackend::GlfwWindow);
        win.value()->swapBuffers();
        win.value()->releaseCurrent();
    } else {
        WARN("window creation failed with a display set: " << win.error());
    }
}
