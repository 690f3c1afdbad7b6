#pragma once
// The window's side of a finished frame: the texture the viewer shows it in, and
// the read-back of what the window shows (the viewer's `screenshot`).

#include <terracast/core/Shading.h>

namespace terracast::gpu {

/// A texture holding the displayed frame, drawn by blitting it to the window's
/// framebuffer. @attention every member runs on the thread whose GL context is
/// current, the one that created it.
class FrameTexture {
  public:
    FrameTexture();
    ~FrameTexture();
    FrameTexture(const FrameTexture&) = delete;
    FrameTexture& operator=(const FrameTexture&) = delete;

    /// Replaces the texture's pixels (RGB8, row 0 at the top), reallocating it
    /// when the size changed.
    void upload(const RgbImage& image);
    /// Draws the frame over the whole default framebuffer of fbWidth × fbHeight
    /// pixels (row 0 of the image at the top); nothing before the first upload.
    void draw(int fbWidth, int fbHeight) const;

  private:
    unsigned _texture = 0, _fbo = 0;  // GLuint
    int _width = 0, _height = 0;
};

/// The window's pixels as they are now (the back buffer of the current context,
/// fbWidth × fbHeight), row 0 at the top.
RgbImage readWindow(int fbWidth, int fbHeight);

}  // namespace terracast::gpu
