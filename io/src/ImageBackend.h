#pragma once
// The narrow interface between terracast_io and libterracast_oiio.so, the module
// that holds every OpenImageIO call (io/oiio/OiioBackend.cpp). terracast_io opens it
// with dlopen on the first image it reads, writes or draws text into (imageBackend()):
// libOpenImageIO.so.2.4 pulls ~150 shared libraries into a Debian 12 process and
// costs 0.4 s before main (BENCHMARKS.md, "Start-up time"), which commands that
// touch no image (viewshed, los, info, GeoTIFF exports) should not pay.
//
// Plain types only, and no logic: staging, write-error checks, read-back and the
// messages stay in terracast_io. The module links OpenImageIO and nothing of
// terracast's (no static library with global state, such as TempRegistry's signal
// handlers). Not part of io's API.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io::detail {

/// Bumped whenever a type below changes: a module from another build refuses to load.
inline constexpr int kImageBackendVersion = 1;
/// The module's file name; dlopen finds it through the executable's RUNPATH
/// ($ORIGIN/../lib: build/lib beside build/app, build/tests, ...).
inline constexpr const char* kImageBackendLibrary = "libterracast_oiio.so";
/// Its one exported symbol, an ImageBackendEntry.
inline constexpr const char* kImageBackendEntryName = "terracast_oiio_backend";

/// Where an image encoder's bytes go (ImageOutput.cpp's DescriptorSink: our own
/// descriptor). The module wraps it in an OpenImageIO IOProxy.
class ByteSink {
  public:
    virtual ~ByteSink() = default;
    /// Writes `size` bytes at byte `offset`; returns how many were written (fewer
    /// after an error, which the sink remembers).
    virtual std::size_t pwrite(const void* data, std::size_t size, std::uint64_t offset) = 0;
    /// The end of the furthest write so far, in bytes.
    virtual std::uint64_t size() const = 0;
};

/// One metadata attribute of an image being written.
struct ImageAttribute {
    enum class Type { Text, Int, Floats };
    std::string name;
    Type type = Type::Text;
    std::string text;
    int intValue = 0;
    std::vector<float> floats;  ///< one float, or an array (EXIF's rational triples)
};

/// What an image being written holds: its size, channels, sample type and
/// attributes (in the order given).
struct ImageLayout {
    int width = 0;
    int height = 0;
    int channels = 0;
    bool floatSamples = false;              ///< 32-bit float, else 8-bit unsigned
    std::vector<std::string> channelNames;  ///< empty: OpenImageIO's (R, G, B, ...)
    std::vector<ImageAttribute> attributes;
};

/// Whether an operation succeeded, and OpenImageIO's error text (possibly several
/// lines, possibly empty even on failure).
struct ImageOutcome {
    bool ok = false;
    std::string error;
};

/// An encoder for one format, chosen by the file name's extension.
class ImageWriter {
  public:
    virtual ~ImageWriter() = default;
    /// Whether the format writes through an IOProxy (a ByteSink); else it opens
    /// the path itself.
    virtual bool supportsByteSink() const = 0;
    /// Opens `path` (the name the format sees), writes every pixel (row-major,
    /// channels interleaved, layout's sample type) and closes. With `sink` the bytes
    /// go there (only where supportsByteSink()); it must outlive the call.
    virtual ImageOutcome write(const std::string& path, const ImageLayout& layout,
                               const void* pixels, ByteSink* sink) = 0;
};

/// An open image file.
class ImageReader {
  public:
    virtual ~ImageReader() = default;
    virtual int width() const = 0;
    virtual int height() const = 0;
    virtual int channels() const = 0;
    /// A text attribute ("terracast:camera", "ImageDescription"); "" when absent.
    virtual std::string textAttribute(const std::string& name) const = 0;
    /// Decodes rows [yBegin, yEnd) of every channel as float into `out`
    /// (width × channels × rows). False with error() when they do not decode.
    virtual bool readRowsAsFloat(int yBegin, int yEnd, float* out) = 0;
    /// OpenImageIO's error text for this file (clears it).
    virtual std::string error() = 0;
    virtual void close() = 0;
};

/// A text's box in a font, in pixels relative to the left end of its baseline
/// (x grows right, y down): [xBegin, xEnd) × [yBegin, yEnd).
struct TextBox {
    int xBegin = 0;
    int yBegin = 0;
    int xEnd = 0;
    int yEnd = 0;
};

/// Every OpenImageIO operation terracast uses. The module's one instance is
/// stateless and may be used from any thread.
class ImageBackend {
  public:
    virtual ~ImageBackend() = default;
    /// Whether OpenImageIO has a writer for `path`'s extension.
    virtual bool canWrite(const std::string& path) const = 0;
    /// The writer for `path`'s extension; nullptr when there is none.
    virtual std::unique_ptr<ImageWriter> createWriter(const std::string& path) const = 0;
    /// Opens `path` and reads its header; nullptr with OpenImageIO's error text in
    /// `error` when it cannot (the text is consumed either way).
    virtual std::unique_ptr<ImageReader> open(const std::string& path,
                                              std::string& error) const = 0;
    /// `text`'s box at `sizePx` in the TrueType font at `fontPath`; nullopt when the
    /// font cannot render it.
    virtual std::optional<TextBox> textBox(const std::string& text, int sizePx,
                                           const std::string& fontPath) const = 0;
    /// Draws `text` into 8-bit RGB pixels (width × height, row-major) in `rgbColor`
    /// (0..1), its baseline's left end at (x, y).
    virtual ImageOutcome renderText(std::uint8_t* rgb, int width, int height, int x, int y,
                                    const std::string& text, int sizePx,
                                    const std::string& fontPath,
                                    const float (&rgbColor)[3]) const = 0;
};

/// The module's entry point: its backend, or nullptr when `version` is not
/// kImageBackendVersion (a module from another build).
using ImageBackendEntry = const ImageBackend* (*)(int version);

/// The image backend, loaded once (thread-safe) on first use. Fails with one line,
/// "cannot load terracast's image module libterracast_oiio.so (<dlerror()>); <what to
/// do>", when the module is missing or from another build; every later call fails alike.
Result<const ImageBackend*> imageBackend();

}  // namespace terracast::io::detail
