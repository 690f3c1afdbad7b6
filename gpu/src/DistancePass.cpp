#include <terracast/gpu/DistancePass.h>

#include <GL/glcorearb.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include <terracast/core/Check.h>
#include <terracast/core/Timing.h>
#include <terracast/gpu/EmbeddedShaders.h>
#include <terracast/gpu/GlError.h>

namespace terracast::gpu {

namespace {

Result<GLuint> compile(GLenum stage, const char* source, const char* name) {
    const GLuint s = glCreateShader(stage);
    glShaderSource(s, 1, &source, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        std::array<char, 4096> log{};
        glGetShaderInfoLog(s, GLsizei(log.size()), nullptr, log.data());
        glDeleteShader(s);
        std::string line(log.data());
        for (char& c : line)
            if (c == '\n') c = ' ';
        return Result<GLuint>::failure(std::string("shader ") + name + ": " + line);
    }
    return s;
}

Result<GLuint> link(const char* vs, const char* fs, const char* vsName, const char* fsName) {
    auto v = compile(GL_VERTEX_SHADER, vs, vsName);
    if (!v) return Result<GLuint>::failure(v.error());
    auto f = compile(GL_FRAGMENT_SHADER, fs, fsName);
    if (!f) {
        glDeleteShader(v.value());
        return Result<GLuint>::failure(f.error());
    }
    const GLuint p = glCreateProgram();
    glAttachShader(p, v.value());
    glAttachShader(p, f.value());
    glLinkProgram(p);
    glDeleteShader(v.value());
    glDeleteShader(f.value());
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        std::array<char, 4096> log{};
        glGetProgramInfoLog(p, GLsizei(log.size()), nullptr, log.data());
        glDeleteProgram(p);
        return Result<GLuint>::failure(std::string("linking ") + vsName + " and " + fsName + ": " +
                                       log.data());
    }
    return p;
}

}  // namespace

struct DistancePass::Impl {
    struct Slot {
        GLuint pbo = 0;
        GLsizeiptr pboBytes = 0;
        // GL_TIMESTAMP pair around the pass: Mesa's llvmpipe reports a timestamp,
        // not a duration, for GL_TIME_ELAPSED queries, so elapsed time is end - begin.
        GLuint query[2] = {0, 0};
        GLsync fence = nullptr;
        DistanceFrame frame;  // metadata and stats until fetched
    };

    Terrain terrain;
    BoxCut cut;
    RoundBoxCache roundBoxes;  // the round Earth's node boxes, from frame to frame
    // The cut's lists and boxes, their storage kept from frame to frame.
    CutScratch cutScratch;
    CutFrame flatCut;
    RoundCutFrame roundCut;
    std::thread::id thread = std::this_thread::get_id();
    GLuint program = 0, vao = 0, instances = 0, fbo = 0, colour = 0;
    GLsizeiptr instanceBytes = 0;
    int fbWidth = 0, fbHeight = 0;
    std::array<Slot, kRingSize> ring{};
    int head = 0, count = 0;
    struct {
        GLint cameraCell, cameraFrac, viewFromWorld, worldFromGridXY, exaggeration, gridPerWorld,
            tan, fullscreen, viewport, right, up, forward, gridFromWorldXY, shrink;
    } u{};
    // The round Earth's oriented boxes (BoxCut.h): their own program and attributes.
    GLuint obbProgram = 0, obbVao = 0;
    struct {
        GLint viewFromWorld, tan, fullscreen, viewport, right, up, forward, shrink;
    } ou{};

    ~Impl() {
        for (Slot& s : ring) {
            if (s.fence) glDeleteSync(s.fence);
            if (s.pbo) glDeleteBuffers(1, &s.pbo);
            if (s.query[0]) glDeleteQueries(2, s.query);
        }
        if (colour) glDeleteRenderbuffers(1, &colour);
        if (fbo) glDeleteFramebuffers(1, &fbo);
        if (instances) glDeleteBuffers(1, &instances);
        if (vao) glDeleteVertexArrays(1, &vao);
        if (program) glDeleteProgram(program);
        if (obbVao) glDeleteVertexArrays(1, &obbVao);
        if (obbProgram) glDeleteProgram(obbProgram);
    }

    void pointAttributes(std::size_t firstInstance) {
        glBindBuffer(GL_ARRAY_BUFFER, instances);
        const std::size_t base = firstInstance * sizeof(BoxInstance);
        for (GLuint a = 0; a < 3; ++a) {
            glVertexAttribPointer(a, 4, GL_FLOAT, GL_FALSE, GLsizei(sizeof(BoxInstance)),
                                  reinterpret_cast<const void*>(base + a * sizeof(glm::vec4)));
        }
    }
    void pointObbAttributes(std::size_t firstInstance) {
        glBindBuffer(GL_ARRAY_BUFFER, instances);
        const std::size_t base = firstInstance * sizeof(ObbInstance);
        for (GLuint a = 0; a < 4; ++a) {
            glVertexAttribPointer(a, 4, GL_FLOAT, GL_FALSE, GLsizei(sizeof(ObbInstance)),
                                  reinterpret_cast<const void*>(base + a * sizeof(glm::vec4)));
        }
    }
    /// Uploads raster instances, then full-screen ones, into one orphaned buffer.
    template <typename T>
    void upload(const std::vector<T>& raster, const std::vector<T>& fullscreen) {
        const std::size_t n = raster.size() + fullscreen.size();
        const GLsizeiptr bytes = GLsizeiptr(std::max<std::size_t>(n, 1) * sizeof(T));
        glBindBuffer(GL_ARRAY_BUFFER, instances);
        glBufferData(GL_ARRAY_BUFFER, bytes, nullptr, GL_STREAM_DRAW);
        instanceBytes = bytes;
        const GLsizeiptr rasterBytes = GLsizeiptr(raster.size() * sizeof(T));
        if (rasterBytes) glBufferSubData(GL_ARRAY_BUFFER, 0, rasterBytes, raster.data());
        if (!fullscreen.empty())
            glBufferSubData(GL_ARRAY_BUFFER, rasterBytes, GLsizeiptr(fullscreen.size() * sizeof(T)),
                            fullscreen.data());
    }

    void drawFlat(const CutFrame& frame, const Camera& camera, double tanY) {
        glUseProgram(program);
        glUniform2f(u.cameraCell, frame.cameraCell.x, frame.cameraCell.y);
        glUniform3f(u.cameraFrac, frame.cameraFrac.x, frame.cameraFrac.y, frame.cameraFrac.z);
        glUniformMatrix3fv(u.viewFromWorld, 1, GL_FALSE, &frame.viewFromWorld[0][0]);
        glUniformMatrix2fv(u.worldFromGridXY, 1, GL_FALSE, &frame.worldFromGridXY[0][0]);
        glUniformMatrix2fv(u.gridFromWorldXY, 1, GL_FALSE, &frame.gridFromWorldXY[0][0]);
        glUniform1f(u.exaggeration, frame.exaggeration);
        glUniform3f(u.gridPerWorld, frame.gridPerWorld.x, frame.gridPerWorld.y,
                    frame.gridPerWorld.z);
        glUniform2f(u.tan, float(tanY * camera.aspect()), float(tanY));
        glUniform2f(u.viewport, float(camera.width), float(camera.height));
        glUniform3f(u.right, float(camera.right.x), float(camera.right.y), float(camera.right.z));
        glUniform3f(u.up, float(camera.up.x), float(camera.up.y), float(camera.up.z));
        glUniform3f(u.forward, float(camera.forward.x), float(camera.forward.y),
                    float(camera.forward.z));
        glUniform1f(u.shrink, kDistanceShrink);

        glBindVertexArray(vao);
        if (!frame.rasterBoxes.empty()) {
            pointAttributes(0);
            glUniform1i(u.fullscreen, 0);
            // Only the faces towards the camera: every raster box lies wholly in front of
            // it (the cut sends the others full-screen), so its front faces cover its
            // projection, and the fragment's slab test does not depend on the face. Half
            // the triangles reach the rasterizer. The cube's triangles are wound with
            // their normals inwards in grid space; a front face is then counter-clockwise
            // on screen when grid to world mirrors (north-up rasters), clockwise when not.
            glEnable(GL_CULL_FACE);
            glCullFace(GL_BACK);
            glFrontFace(glm::determinant(frame.worldFromGridXY) < 0.0f ? GL_CCW : GL_CW);
            glDrawArraysInstanced(GL_TRIANGLES, 0, 36, GLsizei(frame.rasterBoxes.size()));
            glDisable(GL_CULL_FACE);
        }
        if (!frame.fullscreenBoxes.empty()) {
            pointAttributes(frame.rasterBoxes.size());
            glUniform1i(u.fullscreen, 1);
            glDrawArraysInstanced(GL_TRIANGLES, 0, 3, GLsizei(frame.fullscreenBoxes.size()));
        }
        glBindVertexArray(0);
    }

    void drawRound(const RoundCutFrame& frame, const Camera& camera, double tanY) {
        glUseProgram(obbProgram);
        glUniformMatrix3fv(ou.viewFromWorld, 1, GL_FALSE, &frame.viewFromWorld[0][0]);
        glUniform2f(ou.tan, float(tanY * camera.aspect()), float(tanY));
        glUniform2f(ou.viewport, float(camera.width), float(camera.height));
        glUniform3f(ou.right, float(camera.right.x), float(camera.right.y), float(camera.right.z));
        glUniform3f(ou.up, float(camera.up.x), float(camera.up.y), float(camera.up.z));
        glUniform3f(ou.forward, float(camera.forward.x), float(camera.forward.y),
                    float(camera.forward.z));
        glUniform1f(ou.shrink, kDistanceShrink);
        glBindVertexArray(obbVao);
        if (!frame.rasterBoxes.empty()) {
            pointObbAttributes(0);
            glUniform1i(ou.fullscreen, 0);
            // Front faces only, as drawFlat: the box axes are a rotation (east, north,
            // up), so the inward-wound cube's front faces are clockwise on screen.
            glEnable(GL_CULL_FACE);
            glCullFace(GL_BACK);
            glFrontFace(GL_CW);
            glDrawArraysInstanced(GL_TRIANGLES, 0, 36, GLsizei(frame.rasterBoxes.size()));
            glDisable(GL_CULL_FACE);
        }
        if (!frame.fullscreenBoxes.empty()) {
            pointObbAttributes(frame.rasterBoxes.size());
            glUniform1i(ou.fullscreen, 1);
            glDrawArraysInstanced(GL_TRIANGLES, 0, 3, GLsizei(frame.fullscreenBoxes.size()));
        }
        glBindVertexArray(0);
    }

    Status resize(int width, int height) {
        if (width == fbWidth && height == fbHeight) return success();
        glBindRenderbuffer(GL_RENDERBUFFER, colour);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, width, height);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
        const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE)
            return Status::failure("DistancePass: R32F framebuffer incomplete (0x" +
                                   std::to_string(status) + ")");
        fbWidth = width;
        fbHeight = height;
        return checkGlError("DistancePass: allocating the R32F target");
    }
};

DistancePass::DistancePass(std::unique_ptr<Impl> impl) : _impl(std::move(impl)) {}
DistancePass::~DistancePass() = default;

Result<std::unique_ptr<DistancePass>> DistancePass::create(const Terrain& terrain,
                                                           const BoxCut& cut) {
    using R = Result<std::unique_ptr<DistancePass>>;
    checkGlError("before DistancePass::create");  // not ours: drop stale errors
    auto impl = std::make_unique<Impl>();
    impl->terrain = terrain;
    impl->cut = cut;
    auto program =
        link(shaders::kShader_boxes_vert, shaders::kShader_boxes_frag, "boxes.vert", "boxes.frag");
    if (!program) return R::failure(program.error());
    impl->program = program.value();
    auto obb = link(shaders::kShader_obb_vert, shaders::kShader_obb_frag, "obb.vert", "obb.frag");
    if (!obb) return R::failure(obb.error());
    impl->obbProgram = obb.value();
    {
        const GLuint q = impl->obbProgram;
        auto& o = impl->ou;
        o.viewFromWorld = glGetUniformLocation(q, "uViewFromWorld");
        o.tan = glGetUniformLocation(q, "uTan");
        o.fullscreen = glGetUniformLocation(q, "uFullscreen");
        o.viewport = glGetUniformLocation(q, "uViewport");
        o.right = glGetUniformLocation(q, "uRight");
        o.up = glGetUniformLocation(q, "uUp");
        o.forward = glGetUniformLocation(q, "uForward");
        o.shrink = glGetUniformLocation(q, "uShrink");
    }
    const GLuint p = impl->program;
    auto& u = impl->u;
    u.cameraCell = glGetUniformLocation(p, "uCameraCell");
    u.cameraFrac = glGetUniformLocation(p, "uCameraFrac");
    u.viewFromWorld = glGetUniformLocation(p, "uViewFromWorld");
    u.worldFromGridXY = glGetUniformLocation(p, "uWorldFromGridXY");
    u.exaggeration = glGetUniformLocation(p, "uExaggeration");
    u.gridPerWorld = glGetUniformLocation(p, "uGridPerWorld");
    u.tan = glGetUniformLocation(p, "uTan");
    u.fullscreen = glGetUniformLocation(p, "uFullscreen");
    u.viewport = glGetUniformLocation(p, "uViewport");
    u.right = glGetUniformLocation(p, "uRight");
    u.up = glGetUniformLocation(p, "uUp");
    u.forward = glGetUniformLocation(p, "uForward");
    u.gridFromWorldXY = glGetUniformLocation(p, "uGridFromWorldXY");
    u.shrink = glGetUniformLocation(p, "uShrink");

    glGenVertexArrays(1, &impl->vao);
    glGenBuffers(1, &impl->instances);
    glBindVertexArray(impl->vao);
    glBindBuffer(GL_ARRAY_BUFFER, impl->instances);
    for (GLuint a = 0; a < 3; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribDivisor(a, 1);
    }
    impl->pointAttributes(0);
    glGenVertexArrays(1, &impl->obbVao);
    glBindVertexArray(impl->obbVao);
    for (GLuint a = 0; a < 4; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribDivisor(a, 1);
    }
    impl->pointObbAttributes(0);
    glBindVertexArray(0);
    glGenFramebuffers(1, &impl->fbo);
    glGenRenderbuffers(1, &impl->colour);
    for (auto& s : impl->ring) {
        glGenBuffers(1, &s.pbo);
        glGenQueries(2, s.query);
    }
    if (auto st = checkGlError("DistancePass::create"); !st) return R::failure(st.error());
    return std::unique_ptr<DistancePass>(new DistancePass(std::move(impl)));
}

void DistancePass::setCut(const BoxCut& cut) { _impl->cut = cut; }
const BoxCut& DistancePass::cut() const { return _impl->cut; }
int DistancePass::pending() const { return _impl->count; }

Status DistancePass::submit(const Camera& camera, std::uint64_t frameIndex) {
    Impl& m = *_impl;
    TERRACAST_CHECK(std::this_thread::get_id() == m.thread);
    TERRACAST_CHECK_LT(m.count, kRingSize);
    // The thread's CPU time, not the wall's: on a machine whose cores the cast
    // shares, the wall time would count the cast's time slices.
    const double cpu0 = threadCpuMs();
    const bool round = m.terrain.round();
    std::size_t n = 0, fullscreenCount = 0;
    int levelMin = 0, levelMax = 0;
    if (round) {
        buildRoundCut(m.terrain, camera, m.cut, &m.roundBoxes, m.roundCut, m.cutScratch);
        n = m.roundCut.boxCount();
        fullscreenCount = m.roundCut.fullscreenBoxes.size();
        levelMin = m.roundCut.levelsUsedMin;
        levelMax = m.roundCut.levelsUsedMax;
    } else {
        buildCut(m.terrain, camera, m.cut, m.flatCut, m.cutScratch);
        n = m.flatCut.boxCount();
        fullscreenCount = m.flatCut.fullscreenBoxes.size();
        levelMin = m.flatCut.levelsUsedMin;
        levelMax = m.flatCut.levelsUsedMax;
    }
    if (auto st = m.resize(camera.width, camera.height); !st) return st;
    if (round)
        m.upload(m.roundCut.rasterBoxes, m.roundCut.fullscreenBoxes);
    else
        m.upload(m.flatCut.rasterBoxes, m.flatCut.fullscreenBoxes);
    const double cutMs = threadCpuMs() - cpu0;

    Impl::Slot& slot = m.ring[std::size_t((m.head + m.count) % kRingSize)];
    slot.frame = DistanceFrame{};
    slot.frame.frameIndex = frameIndex;
    slot.frame.width = camera.width;
    slot.frame.height = camera.height;
    slot.frame.stats.cutMs = cutMs;
    slot.frame.stats.boxesDrawn = n;
    slot.frame.stats.fullscreenBoxes = fullscreenCount;
    slot.frame.stats.levelMin = levelMin;
    slot.frame.stats.levelMax = levelMax;

    glQueryCounter(slot.query[0], GL_TIMESTAMP);
    glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
    glViewport(0, 0, camera.width, camera.height);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glDisable(GL_SCISSOR_TEST);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    const float sky[4] = {std::numeric_limits<float>::infinity(), 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, sky);
    glEnable(GL_BLEND);
    glBlendEquation(GL_MIN);
    glBlendFunc(GL_ONE, GL_ONE);
    const double tanY = camera.tanHalfFovY();
    if (!round)
        m.drawFlat(m.flatCut, camera, tanY);
    else
        m.drawRound(m.roundCut, camera, tanY);
    glDisable(GL_BLEND);
    glQueryCounter(slot.query[1], GL_TIMESTAMP);

    // Asynchronous readback into this slot's PBO.
    const GLsizeiptr pixelBytes =
        GLsizeiptr(std::size_t(camera.width) * std::size_t(camera.height) * sizeof(float));
    glBindBuffer(GL_PIXEL_PACK_BUFFER, slot.pbo);
    if (slot.pboBytes != pixelBytes) {
        glBufferData(GL_PIXEL_PACK_BUFFER, pixelBytes, nullptr, GL_STREAM_READ);
        slot.pboBytes = pixelBytes;
    }
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, camera.width, camera.height, GL_RED, GL_FLOAT, nullptr);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    slot.fence = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
    glFlush();
    ++m.count;
    return checkGlError("DistancePass::submit");
}

Result<DistanceFrame> DistancePass::fetch(std::vector<float> reuse) {
    using R = Result<DistanceFrame>;
    Impl& m = *_impl;
    TERRACAST_CHECK(std::this_thread::get_id() == m.thread);
    if (m.count == 0) return R::failure("DistancePass::fetch: no frame submitted");
    Impl::Slot& slot = m.ring[std::size_t(m.head)];
    m.head = (m.head + 1) % kRingSize;
    --m.count;
    const auto t0 = SteadyClock::now();

    GLenum wait = GL_TIMEOUT_EXPIRED;
    for (int k = 0; k < 60 && wait == GL_TIMEOUT_EXPIRED; ++k)
        wait = glClientWaitSync(slot.fence, GL_SYNC_FLUSH_COMMANDS_BIT, 1'000'000'000);
    glDeleteSync(slot.fence);
    slot.fence = nullptr;
    if (wait == GL_WAIT_FAILED || wait == GL_TIMEOUT_EXPIRED)
        return R::failure(std::string("DistancePass::fetch: GPU fence ") +
                          (wait == GL_WAIT_FAILED ? "wait failed" : "timed out after 60 s"));

    DistanceFrame frame = std::move(slot.frame);
    const int w = frame.width, h = frame.height;
    frame.startDistance = std::move(reuse);  // every element is written below
    frame.startDistance.resize(std::size_t(w) * std::size_t(h));
    glBindBuffer(GL_PIXEL_PACK_BUFFER, slot.pbo);
    const auto* gl = static_cast<const float*>(
        glMapBufferRange(GL_PIXEL_PACK_BUFFER, 0, slot.pboBytes, GL_MAP_READ_BIT));
    if (!gl) {
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        auto st = checkGlError("DistancePass::fetch: mapping the readback buffer");
        return R::failure(st ? "DistancePass::fetch: mapping the readback buffer failed"
                             : st.error());
    }
    constexpr float kInf = std::numeric_limits<float>::infinity();
    for (int row = 0; row < h; ++row) {  // GL row 0 is the bottom of the image
        const float* src = gl + std::size_t(h - 1 - row) * std::size_t(w);
        float* dst = frame.startDistance.data() + std::size_t(row) * std::size_t(w);
        for (int x = 0; x < w; ++x) {
            const float t = src[x];
            // NaN cannot come from the shader; if a driver made one, start at the camera.
            dst[x] = t >= 3.0e38f ? kInf : (t >= 0.0f ? t : 0.0f);
        }
    }
    glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    GLuint64 begin = 0, end = 0;
    glGetQueryObjectui64v(slot.query[0], GL_QUERY_RESULT, &begin);
    glGetQueryObjectui64v(slot.query[1], GL_QUERY_RESULT, &end);
    frame.stats.gpuMs = end >= begin ? double(end - begin) * 1e-6 : 0.0;
    frame.stats.readbackMs = msSince(t0);
    if (auto st = checkGlError("DistancePass::fetch"); !st) return R::failure(st.error());
    return frame;
}

Result<DistanceFrame> DistancePass::render(const Camera& camera, std::uint64_t frameIndex) {
    TERRACAST_CHECK_EQ(pending(), 0);
    if (auto st = submit(camera, frameIndex); !st) {
        if (pending() > 0) (void)fetch();
        return Result<DistanceFrame>::failure(st.error());
    }
    return fetch();
}

}  // namespace terracast::gpu
