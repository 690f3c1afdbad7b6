#include <terracast/gpu/GlError.h>

#include <cstdio>
#include <string>

#include <GL/glcorearb.h>

namespace terracast::gpu {

namespace {

const char* glErrorName(GLenum e) {
    switch (e) {
        case GL_INVALID_ENUM:
            return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE:
            return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION:
            return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION:
            return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY:
            return "GL_OUT_OF_MEMORY";
        case GL_STACK_OVERFLOW:
            return "GL_STACK_OVERFLOW";
        case GL_STACK_UNDERFLOW:
            return "GL_STACK_UNDERFLOW";
        default:
            return "GL error";
    }
}

void APIENTRY debugCallback(GLenum /*source*/, GLenum type, GLuint /*id*/, GLenum severity,
                            GLsizei /*length*/, const GLchar* message, const void* /*user*/) {
    if (type != GL_DEBUG_TYPE_ERROR && severity != GL_DEBUG_SEVERITY_HIGH) return;
    std::fprintf(stderr, "terracast: GL: %s\n", message);
}

}  // namespace

Status checkGlError(std::string_view where) {
    std::string errors;
    for (int k = 0; k < 16; ++k) {  // a lost context can report errors forever
        const GLenum e = glGetError();
        if (e == GL_NO_ERROR) break;
        errors += (errors.empty() ? "" : ", ") + std::string(glErrorName(e));
    }
    if (errors.empty()) return success();
    return Status::failure(std::string(where) + ": " + errors);
}

bool installGlDebugCallback() {
    GLint major = 0, minor = 0, flags = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    if (major < 4 || (major == 4 && minor < 3)) return false;
    glGetIntegerv(GL_CONTEXT_FLAGS, &flags);
    if (!(flags & GL_CONTEXT_FLAG_DEBUG_BIT)) return false;
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(debugCallback, nullptr);
    return true;
}

}  // namespace terracast::gpu
