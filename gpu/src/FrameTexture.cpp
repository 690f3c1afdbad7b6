#include <terracast/gpu/FrameTexture.h>

#include <GL/glcorearb.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace terracast::gpu {

FrameTexture::FrameTexture() {
    glGenTextures(1, &_texture);
    glGenFramebuffers(1, &_fbo);
}

FrameTexture::~FrameTexture() {
    glDeleteFramebuffers(1, &_fbo);
    glDeleteTextures(1, &_texture);
}

void FrameTexture::upload(const RgbImage& image) {
    glBindTexture(GL_TEXTURE_2D, _texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (image.width != _width || image.height != _height) {
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, image.width, image.height, 0, GL_RGB,
                     GL_UNSIGNED_BYTE, image.rgb.data());
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, _fbo);
        glFramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, _texture,
                               0);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
        _width = image.width;
        _height = image.height;
    } else {
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, image.width, image.height, GL_RGB, GL_UNSIGNED_BYTE,
                        image.rgb.data());
    }
    glBindTexture(GL_TEXTURE_2D, 0);
}

void FrameTexture::draw(int fbWidth, int fbHeight) const {
    if (_width == 0) return;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, _fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, _width, _height, 0, fbHeight, fbWidth, 0, GL_COLOR_BUFFER_BIT,
                      _width == fbWidth && _height == fbHeight ? GL_NEAREST : GL_LINEAR);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

RgbImage readWindow(int fbWidth, int fbHeight) {
    RgbImage image;
    image.width = fbWidth;
    image.height = fbHeight;
    image.rgb.resize(std::size_t(fbWidth) * std::size_t(fbHeight) * 3);
    std::vector<std::uint8_t> rows(image.rgb.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, fbWidth, fbHeight, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
    const std::size_t stride = std::size_t(fbWidth) * 3;
    for (int y = 0; y < fbHeight; ++y)
        std::copy_n(rows.data() + std::size_t(fbHeight - 1 - y) * stride, stride,
                    image.rgb.data() + std::size_t(y) * stride);
    return image;
}

}  // namespace terracast::gpu
