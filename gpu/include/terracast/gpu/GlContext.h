#pragma once
// An OpenGL context, headless (EGL) or in a window (GLFW), behind one interface.
//
// Entry points: the library is compiled with GL_GLEXT_PROTOTYPES and links
// libglvnd's libOpenGL (core 4.5 exports), which dispatches to whichever EGL or
// GLX context is current on the calling thread. No loader library is needed.

#include <memory>
#include <string>

#include <terracast/core/Result.h>

struct GLFWwindow;

namespace terracast::gpu {

/// Which window-system path made the context.
enum class GlBackend {
    EglSurfaceless,  ///< EGL_MESA_platform_surfaceless (Mesa, llvmpipe included)
    EglDevice,       ///< EGL_EXT_platform_device (NVIDIA headless)
    EglDefault,      ///< eglGetDisplay(EGL_DEFAULT_DISPLAY)
    GlfwWindow,      ///< a GLFW window (viewer)
};
const char* toString(GlBackend backend);

/// What the driver reports for a created context.
struct GlInfo {
    GlBackend backend = GlBackend::EglSurfaceless;
    int major = 0;  ///< GL_MAJOR_VERSION: 4 (4.5 asked for first) or 3 (3.3 fallback)
    int minor = 0;
    bool debug = false;    ///< a KHR_debug callback translates driver messages
    std::string renderer;  ///< GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string version;   ///< GL_VERSION
    /// One line for logs: "OpenGL 4.5 core, llvmpipe (...), EGL surfaceless".
    std::string summary() const;
};

/// Creation options.
struct GlContextOptions {
#ifdef NDEBUG
    bool debug = false;  ///< ask for a debug context and install the KHR_debug callback
#else
    bool debug = true;
#endif
};

/// An OpenGL 4.5 core context (3.3 core where 4.5 is not offered).
///
/// Threads: a created context is current on no thread. Call makeCurrent() on the
/// one thread that will issue GL calls (e.g. StartPointPipeline's GL thread);
/// releaseCurrent() before another thread makes it current. A GLFW window must be
/// created, polled and destroyed on the main thread (GLFW's rule); its context may
/// still be made current on another thread.
class GlContext {
  public:
    virtual ~GlContext() = default;
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    /// A headless context: EGL surfaceless platform, then the EGL device platform
    /// (each device in turn), then EGL_DEFAULT_DISPLAY. Render into FBOs; there is
    /// no default framebuffer. Returns one line naming each path's failure; never
    /// aborts (callers print it and fall back to the CPU). The environment variable
    /// TERRACAST_NO_GL=1 makes it fail, as on a machine without EGL.
    static Result<std::unique_ptr<GlContext>> createHeadless(const GlContextOptions& options = {});

    /// A GLFW window of `width` × `height` screen coordinates with its context.
    /// Fails (a value, not a crash) without a display.
    static Result<std::unique_ptr<GlContext>> createWindow(int width, int height,
                                                           const std::string& title,
                                                           const GlContextOptions& options = {});

    /// Makes the context current on the calling thread.
    virtual Status makeCurrent() = 0;
    /// Detaches the context from the calling thread.
    virtual void releaseCurrent() = 0;
    /// Presents the window's back buffer (no-op when headless).
    virtual void swapBuffers() {}
    /// The GLFW window, or null when headless.
    virtual GLFWwindow* window() const { return nullptr; }

    const GlInfo& info() const { return _info; }

  protected:
    GlContext() = default;
    GlInfo _info;
};

}  // namespace terracast::gpu
