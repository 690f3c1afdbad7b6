#include <terracast/gpu/GlContext.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
#include <GLFW/glfw3.h>

#include <terracast/gpu/GlError.h>

namespace terracast::gpu {

const char* toString(GlBackend backend) {
    switch (backend) {
        case GlBackend::EglSurfaceless:
            return "EGL surfaceless";
        case GlBackend::EglDevice:
            return "EGL device";
        case GlBackend::EglDefault:
            return "EGL default display";
        case GlBackend::GlfwWindow:
            return "GLFW window";
    }
    return "?";
}

std::string GlInfo::summary() const {
    return "OpenGL " + std::to_string(major) + "." + std::to_string(minor) + " core, " + renderer +
           ", " + toString(backend) + (debug ? ", debug" : "");
}

namespace {

/// Fills version and strings from the current context; false if it is unusable.
bool queryInfo(GlInfo& info) {
    const GLubyte* version = glGetString(GL_VERSION);
    const GLubyte* renderer = glGetString(GL_RENDERER);
    if (!version || !renderer) return false;
    info.version = reinterpret_cast<const char*>(version);
    info.renderer = reinterpret_cast<const char*>(renderer);
    glGetIntegerv(GL_MAJOR_VERSION, &info.major);
    glGetIntegerv(GL_MINOR_VERSION, &info.minor);
    return info.major > 3 || (info.major == 3 && info.minor >= 3);
}

// ---------------------------------------------------------------------------------
// EGL

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string eglErrorName(EGLint e) {
    switch (e) {
        case EGL_SUCCESS:
            return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED:
            return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS:
            return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC:
            return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE:
            return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONFIG:
            return "EGL_BAD_CONFIG";
        case EGL_BAD_CONTEXT:
            return "EGL_BAD_CONTEXT";
        case EGL_BAD_DISPLAY:
            return "EGL_BAD_DISPLAY";
        case EGL_BAD_MATCH:
            return "EGL_BAD_MATCH";
        case EGL_BAD_PARAMETER:
            return "EGL_BAD_PARAMETER";
        case EGL_BAD_SURFACE:
            return "EGL_BAD_SURFACE";
        default:
            return "EGL error " + std::to_string(e);
    }
}

/// eglInitialize/eglTerminate are per display, not per context: count users so
/// that destroying one context never terminates a display another one uses.
class EglDisplayRefs {
  public:
    static bool acquire(EGLDisplay d) {
        std::lock_guard lock(mutex());
        int& n = refs()[d];
        if (n == 0) {
            EGLint major = 0, minor = 0;
            if (!eglInitialize(d, &major, &minor)) {
                refs().erase(d);
                return false;
            }
        }
        ++n;
        return true;
    }
    static void release(EGLDisplay d) {
        std::lock_guard lock(mutex());
        auto it = refs().find(d);
        if (it == refs().end()) return;
        if (--it->second == 0) {
            eglTerminate(d);
            refs().erase(it);
        }
    }

  private:
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    static std::map<EGLDisplay, int>& refs() {
        static std::map<EGLDisplay, int> r;
        return r;
    }
};

class EglContext final : public GlContext {
  public:
    EglContext(EGLDisplay display, EGLContext context, GlInfo info)
        : _display(display), _context(context) {
        _info = std::move(info);
    }
    ~EglContext() override {
        if (eglGetCurrentContext() == _context)
            eglMakeCurrent(_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(_display, _context);
        EglDisplayRefs::release(_display);
        // Frees EGL's per-thread state of this thread (EGL 1.4 section 3.11).
        eglReleaseThread();
    }
    Status makeCurrent() override {
        if (!eglMakeCurrent(_display, EGL_NO_SURFACE, EGL_NO_SURFACE, _context))
            return Status::failure("eglMakeCurrent failed: " + eglErrorName(eglGetError()));
        return success();
    }
    void releaseCurrent() override {
        eglMakeCurrent(_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglReleaseThread();  // this thread's EGL state (see ~EglContext)
    }

  private:
    EGLDisplay _display;
    EGLContext _context;
};

/// Tries 4.5 core then 3.3 core on an initialised display; owns one display ref
/// on success. `why` gets the reason on failure.
std::unique_ptr<GlContext> tryDisplay(EGLDisplay display, GlBackend backend,
                                      const GlContextOptions& options, std::string& why) {
    if (display == EGL_NO_DISPLAY) {
        why = "no display";
        return nullptr;
    }
    if (!EglDisplayRefs::acquire(display)) {
        why = "eglInitialize: " + eglErrorName(eglGetError());
        return nullptr;
    }
    auto fail = [&](std::string message) -> std::unique_ptr<GlContext> {
        why = std::move(message);
        EglDisplayRefs::release(display);
        return nullptr;
    };
    const char* ext = eglQueryString(display, EGL_EXTENSIONS);
    if (!hasExtension(ext, "EGL_KHR_surfaceless_context"))
        return fail("no EGL_KHR_surfaceless_context");
    if (!eglBindAPI(EGL_OPENGL_API))
        return fail("eglBindAPI(OpenGL): " + eglErrorName(eglGetError()));

    const EGLint configAttribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    EGLConfig chosen = nullptr;
    if (eglChooseConfig(display, configAttribs, &config, 1, &count) && count > 0) chosen = config;
    if (!chosen && !hasExtension(ext, "EGL_KHR_no_config_context"))
        return fail("no EGL config renders OpenGL");

    const int versions[][2] = {{4, 5}, {3, 3}};
    for (const auto& v : versions) {
        std::vector<EGLint> attribs = {
            EGL_CONTEXT_MAJOR_VERSION,       v[0],
            EGL_CONTEXT_MINOR_VERSION,       v[1],
            EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT};
        if (options.debug) attribs.insert(attribs.end(), {EGL_CONTEXT_OPENGL_DEBUG, EGL_TRUE});
        attribs.push_back(EGL_NONE);
        EGLContext ctx = eglCreateContext(display, chosen ? chosen : EGL_NO_CONFIG_KHR,
                                          EGL_NO_CONTEXT, attribs.data());
        if (ctx == EGL_NO_CONTEXT) {
            why = "eglCreateContext(" + std::to_string(v[0]) + "." + std::to_string(v[1]) +
                  " core): " + eglErrorName(eglGetError());
            continue;
        }
        if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
            why = "eglMakeCurrent: " + eglErrorName(eglGetError());
            eglDestroyContext(display, ctx);
            continue;
        }
        GlInfo info;
        info.backend = backend;
        const bool usable = queryInfo(info);
        if (usable && options.debug) info.debug = installGlDebugCallback();
        eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (!usable) {
            why = "context reports no OpenGL 3.3 (" + info.version + ")";
            eglDestroyContext(display, ctx);
            continue;
        }
        return std::make_unique<EglContext>(display, ctx, std::move(info));
    }
    return fail(why);
}

// ---------------------------------------------------------------------------------
// GLFW

class GlfwContext final : public GlContext {
  public:
    GlfwContext(GLFWwindow* window, GlInfo info) : _window(window) { _info = std::move(info); }
    ~GlfwContext() override {
        if (glfwGetCurrentContext() == _window) glfwMakeContextCurrent(nullptr);
        glfwDestroyWindow(_window);
        releaseGlfw();
    }
    Status makeCurrent() override {
        glfwMakeContextCurrent(_window);
        if (glfwGetCurrentContext() != _window)
            return Status::failure("glfwMakeContextCurrent failed");
        return success();
    }
    void releaseCurrent() override { glfwMakeContextCurrent(nullptr); }
    void swapBuffers() override { glfwSwapBuffers(_window); }
    GLFWwindow* window() const override { return _window; }

    /// glfwInit/glfwTerminate are process-wide: count windows.
    static bool acquireGlfw(std::string& why) {
        std::lock_guard lock(glfwMutex());
        if (glfwUsers() == 0) {
            glfwSetErrorCallback(nullptr);
            if (!glfwInit()) {
                const char* description = nullptr;
                glfwGetError(&description);
                why = std::string("glfwInit failed") + (description ? ": " : "") +
                      (description ? description : "");
                return false;
            }
        }
        ++glfwUsers();
        return true;
    }
    static void releaseGlfw() {
        std::lock_guard lock(glfwMutex());
        if (--glfwUsers() == 0) glfwTerminate();
    }

  private:
    static std::mutex& glfwMutex() {
        static std::mutex m;
        return m;
    }
    static int& glfwUsers() {
        static int n = 0;
        return n;
    }
    GLFWwindow* _window;
};

}  // namespace

Result<std::unique_ptr<GlContext>> GlContext::createHeadless(const GlContextOptions& options) {
    using Ptr = std::unique_ptr<GlContext>;
    // The switch that makes a machine without EGL reproducible anywhere (tests, CI).
    if (const char* off = std::getenv("TERRACAST_NO_GL"); off && std::string(off) == "1")
        return Result<Ptr>::failure("OpenGL disabled by TERRACAST_NO_GL=1");
    std::string report;
    auto note = [&](const char* path, const std::string& why) {
        report += (report.empty() ? "" : "; ") + std::string(path) + ": " + why;
    };
    const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    const bool platforms = getPlatformDisplay && hasExtension(clientExt, "EGL_EXT_platform_base");

    std::string why;
    if (platforms && hasExtension(clientExt, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay d =
            getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (Ptr c = tryDisplay(d, GlBackend::EglSurfaceless, options, why)) return c;
        note("surfaceless", why);
    } else {
        note("surfaceless", "EGL_MESA_platform_surfaceless not offered");
    }

    auto queryDevices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    if (platforms && queryDevices && hasExtension(clientExt, "EGL_EXT_platform_device")) {
        EGLint n = 0;
        std::vector<EGLDeviceEXT> devices(16);
        if (queryDevices(EGLint(devices.size()), devices.data(), &n) && n > 0) {
            for (EGLint k = 0; k < n; ++k) {
                EGLDisplay d =
                    getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[std::size_t(k)], nullptr);
                if (Ptr c = tryDisplay(d, GlBackend::EglDevice, options, why)) return c;
            }
            note("device", why);
        } else {
            note("device", "no EGL devices");
        }
    } else {
        note("device", "EGL_EXT_platform_device not offered");
    }

    if (Ptr c = tryDisplay(eglGetDisplay(EGL_DEFAULT_DISPLAY), GlBackend::EglDefault, options, why))
        return c;
    note("default display", why);
    return Result<Ptr>::failure("no headless OpenGL 3.3+ context (" + report + ")");
}

Result<std::unique_ptr<GlContext>> GlContext::createWindow(int width, int height,
                                                           const std::string& title,
                                                           const GlContextOptions& options) {
    using Ptr = std::unique_ptr<GlContext>;
    std::string why;
    if (!GlfwContext::acquireGlfw(why)) return Result<Ptr>::failure("no OpenGL window: " + why);
    const int versions[][2] = {{4, 5}, {3, 3}};
    for (const auto& v : versions) {
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, v[0]);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, v[1]);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, options.debug ? GLFW_TRUE : GLFW_FALSE);
        GLFWwindow* window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
        if (!window) {
            const char* description = nullptr;
            glfwGetError(&description);
            why = description ? description : "glfwCreateWindow failed";
            continue;
        }
        glfwMakeContextCurrent(window);
        GlInfo info;
        info.backend = GlBackend::GlfwWindow;
        const bool usable = queryInfo(info);
        if (usable && options.debug) info.debug = installGlDebugCallback();
        glfwMakeContextCurrent(nullptr);
        if (!usable) {
            why = "context reports no OpenGL 3.3 (" + info.version + ")";
            glfwDestroyWindow(window);
            continue;
        }
        return Ptr(std::make_unique<GlfwContext>(window, std::move(info)));
    }
    GlfwContext::releaseGlfw();
    return Result<Ptr>::failure("no OpenGL window: " + why);
}

}  // namespace terracast::gpu
