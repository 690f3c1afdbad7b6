// libterracast_oiio.so: every OpenImageIO call terracast makes, behind the plain
// interface of io/src/ImageBackend.h. terracast_io loads it with dlopen on first use
// (ImageBackend.cpp), so that only commands that read or write an image load
// OpenImageIO. No logic of terracast's lives here; it links OpenImageIO alone.

#include "ImageBackend.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

namespace terracast::io::detail {

namespace {

/// OpenImageIO's output into a ByteSink (terracast's own descriptor).
class SinkProxy final : public OIIO::Filesystem::IOProxy {
  public:
    SinkProxy(ByteSink& sink, const std::string& name) : IOProxy(name, Write), _sink(sink) {}
    const char* proxytype() const override { return "terracast-fd"; }
    size_t write(const void* buf, size_t size) override {
        const size_t n = pwrite(buf, size, m_pos);
        m_pos += int64_t(n);
        return n;
    }
    size_t pwrite(const void* buf, size_t size, int64_t offset) override {
        return _sink.pwrite(buf, size, std::uint64_t(offset));
    }
    size_t read(void*, size_t) override { return 0; }
    size_t pread(void*, size_t, int64_t) override { return 0; }
    size_t size() const override { return size_t(_sink.size()); }

  private:
    ByteSink& _sink;
};

OIIO::ImageSpec toSpec(const ImageLayout& layout) {
    OIIO::ImageSpec spec(layout.width, layout.height, layout.channels,
                         layout.floatSamples ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    if (!layout.channelNames.empty()) spec.channelnames = layout.channelNames;
    for (const ImageAttribute& a : layout.attributes) {
        switch (a.type) {
            case ImageAttribute::Type::Text:
                spec.attribute(a.name, a.text);
                break;
            case ImageAttribute::Type::Int:
                spec.attribute(a.name, a.intValue);
                break;
            case ImageAttribute::Type::Floats:
                if (a.floats.size() == 1)
                    spec.attribute(a.name, a.floats[0]);
                else
                    spec.attribute(a.name,
                                   OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, int(a.floats.size())),
                                   a.floats.data());
                break;
        }
    }
    return spec;
}

class OiioWriter final : public ImageWriter {
  public:
    explicit OiioWriter(std::unique_ptr<OIIO::ImageOutput> out) : _out(std::move(out)) {}
    bool supportsByteSink() const override { return _out->supports("ioproxy"); }
    ImageOutcome write(const std::string& path, const ImageLayout& layout, const void* pixels,
                       ByteSink* sink) override {
        std::optional<SinkProxy> proxy;
        if (sink) {
            proxy.emplace(*sink, path);
            _out->set_ioproxy(&*proxy);
        }
        const OIIO::ImageSpec spec = toSpec(layout);
        const bool written = _out->open(path, spec) && _out->write_image(spec.format, pixels);
        const bool closed = _out->close();
        ImageOutcome outcome{written && closed, _out->geterror()};
        _out.reset();  // before the proxy goes
        return outcome;
    }

  private:
    std::unique_ptr<OIIO::ImageOutput> _out;
};

class OiioReader final : public ImageReader {
  public:
    explicit OiioReader(std::unique_ptr<OIIO::ImageInput> in) : _in(std::move(in)) {}
    int width() const override { return _in->spec().width; }
    int height() const override { return _in->spec().height; }
    int channels() const override { return _in->spec().nchannels; }
    std::string textAttribute(const std::string& name) const override {
        return _in->spec().get_string_attribute(name);
    }
    bool readRowsAsFloat(int yBegin, int yEnd, float* out) override {
        return _in->read_scanlines(0, 0, yBegin, yEnd, 0, 0, _in->spec().nchannels,
                                   OIIO::TypeDesc::FLOAT, out);
    }
    std::string error() override { return _in->geterror(); }
    void close() override { _in->close(); }

  private:
    std::unique_ptr<OIIO::ImageInput> _in;
};

class OiioBackend final : public ImageBackend {
  public:
    bool canWrite(const std::string& path) const override {
        return bool(OIIO::ImageOutput::create(path));
    }
    std::unique_ptr<ImageWriter> createWriter(const std::string& path) const override {
        auto out = OIIO::ImageOutput::create(path);
        if (!out) return nullptr;
        return std::make_unique<OiioWriter>(std::move(out));
    }
    std::unique_ptr<ImageReader> open(const std::string& path, std::string& error) const override {
        auto in = OIIO::ImageInput::open(path);
        if (!in) {
            error = OIIO::geterror();
            return nullptr;
        }
        return std::make_unique<OiioReader>(std::move(in));
    }
    std::optional<TextBox> textBox(const std::string& text, int sizePx,
                                   const std::string& fontPath) const override {
        const OIIO::ROI r = OIIO::ImageBufAlgo::text_size(text, sizePx, fontPath);
        if (!r.defined()) return std::nullopt;
        return TextBox{r.xbegin, r.ybegin, r.xend, r.yend};
    }
    ImageOutcome renderText(std::uint8_t* rgb, int width, int height, int x, int y,
                            const std::string& text, int sizePx, const std::string& fontPath,
                            const float (&rgbColor)[3]) const override {
        OIIO::ImageBuf buf(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8), rgb);
        const bool ok =
            OIIO::ImageBufAlgo::render_text(buf, x, y, text, sizePx, fontPath, rgbColor);
        return {ok, ok ? std::string() : buf.geterror()};
    }
};

}  // namespace

}  // namespace terracast::io::detail

extern "C" __attribute__((visibility("default"))) const terracast::io::detail::ImageBackend*
terracast_oiio_backend(int version) {
    static const terracast::io::detail::OiioBackend backend;
    return version == terracast::io::detail::kImageBackendVersion ? &backend : nullptr;
}
