// The OpenImageIO plugin of ibl::io (codec.h): every image format but EXR
// (PNG, Radiance HDR, TIFF, JPEG, ...), and the heatmaps' text labels.
// Built as libibl_oiio.so and opened by io.cpp on first use, so the ~260
// shared libraries OpenImageIO loads are paid only by a process that needs
// them.
//
// Reading goes straight from ImageInput into the Image float buffer (one
// read per contiguous run of wanted channels; float scanline files with no
// copy at all, other types through a ~4 MB chunk), so the peak is the image
// plus one chunk. Writing goes through write_scanlines in chunks of rows,
// through an IOProxy on the temporary file's descriptor (CheckedFd), so
// every short write is seen even where a format's writer ignores it
// (OpenImageIO's PNG writer does not check fclose).
#include <algorithm>
#include <cstring>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include "codec.h"

namespace ibl::detail {
namespace {


// ---- reading ------------------------------------------------------------------

struct ChannelRun {
    int chBegin = 0, chEnd = 0, slot = 0;
};

// Rows per native read: about 4 MB of native data, at least 256 rows.
int readChunkRows(std::size_t nativeRowBytes) {
    const std::size_t rows = (std::size_t(4) << 20) / std::max<std::size_t>(1, nativeRowBytes);
    return static_cast<int>(std::clamp<std::size_t>(rows, 256, 1 << 20));
}

// Scanline files with one data format: read_native_scanlines straight into
// img when the run is the whole float pixel, else chunk by chunk through a
// small buffer converted with strides. (OpenImageIO 2.4's read_image and
// read_scanlines decode into a temporary of up to 64 MB per call and copy.)
bool readRunNative(OIIO::ImageInput& in, const ChannelRun& run, Image& img) {
    const OIIO::ImageSpec& spec = in.spec();
    const int nch = run.chEnd - run.chBegin;
    const int y0 = spec.y, z0 = spec.z;
    if (spec.format == OIIO::TypeFloat && run.slot == 0 && nch == img.channels)
        return in.read_native_scanlines(in.current_subimage(), 0, y0, y0 + img.height, z0, run.chBegin, run.chEnd,
                                        img.pixels.data());
    const std::size_t pixelBytes = spec.format.size() * nch;
    const std::size_t rowBytes = pixelBytes * img.width;
    const int rows = std::min(img.height, readChunkRows(rowBytes));
    std::vector<std::byte> buffer(rowBytes * rows);
    const OIIO::stride_t xstride = img.channels * sizeof(float);
    for (int y = 0; y < img.height; y += rows) {
        const int y1 = std::min(img.height, y + rows);
        if (!in.read_native_scanlines(in.current_subimage(), 0, y0 + y, y0 + y1, z0, run.chBegin, run.chEnd,
                                      buffer.data()))
            return false;
        if (!OIIO::convert_image(nch, img.width, y1 - y, 1, buffer.data(), spec.format, pixelBytes, rowBytes,
                                 OIIO::AutoStride, img.row(y) + run.slot, OIIO::TypeFloat, xstride,
                                 xstride * img.width, OIIO::AutoStride))
            return false;
    }
    return true;
}

// Reads the planned channels into img. Channels adjacent both in the file and
// in img are read together (normally all of them in one run).
Status readPixels(const std::string& path, OIIO::ImageInput& in, const ChannelPlan& plan, Image& img) {
    std::vector<std::pair<int, int>> wanted;  // (file channel, img channel), by file channel
    const int colourSlots = plan.luminance() ? 1 : 3;
    for (int s = 0; s < colourSlots; ++s) wanted.emplace_back(plan.rgb[s], s);
    if (plan.alpha >= 0) wanted.emplace_back(plan.alpha, 3);
    std::sort(wanted.begin(), wanted.end());
    const OIIO::ImageSpec& spec = in.spec();
    // Tiled files and per-channel formats take OpenImageIO's general path.
    const bool native = spec.tile_width == 0 && spec.channelformats.empty();
    const OIIO::stride_t xstride = img.channels * sizeof(float);
    if (in.has_error()) (void)in.geterror();  // start clean: messages below are about the pixels
    for (std::size_t k = 0; k < wanted.size();) {
        std::size_t end = k + 1;
        while (end < wanted.size() && wanted[end].first == wanted[end - 1].first + 1 &&
               wanted[end].second == wanted[end - 1].second + 1)
            ++end;
        const ChannelRun run{wanted[k].first, wanted[end - 1].first + 1, wanted[k].second};
        const bool ok = native ? readRunNative(in, run, img)
                               : in.read_image(in.current_subimage(), 0, run.chBegin, run.chEnd, OIIO::TypeFloat,
                                               img.pixels.data() + run.slot, xstride, xstride * img.width);
        if (!ok) {
            const std::string why = in.geterror();
            return fileError(path, "cannot read pixels (" + (why.empty() ? "file damaged or truncated" : why) + ")");
        }
        k = end;
    }
    // The JPEG and TIFF readers report a truncated file as success (libjpeg
    // pads with grey, libtiff leaves rows unread) and only leave a message.
    if (in.has_error()) return fileError(path, "damaged or truncated (" + in.geterror() + ")");
    if (plan.luminance()) {
        for (std::size_t p = 0, n = img.pixelCount(); p < n; ++p) {
            float* px = img.pixels.data() + p * img.channels;
            px[1] = px[2] = px[0];
        }
    }
    return okStatus();
}

Status checkSpec(const std::string& path, const OIIO::ImageSpec& spec) {
    if (spec.deep) return fileError(path, "deep images are not supported");
    if (spec.depth > 1) return fileError(path, "volume images are not supported");
    if (spec.width <= 0 || spec.height <= 0) return fileError(path, "image has no pixels");
    // The library's size limit (layout.h): 2^31 texels.
    if (static_cast<long long>(spec.width) * spec.height > (1LL << 31))
        return fileError(path, std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                                   " is larger than 2^31 texels");
    return okStatus();
}

std::optional<Layout> textureLayout(const OIIO::ImageSpec& spec) {
    const std::string tf = spec.get_string_attribute("textureformat");
    if (tf == "LatLong Environment") return Layout::latlong;
    if (tf == "CubeFace Environment") return Layout::vstrip;
    return std::nullopt;
}

Result<Decoded> readOiio(const std::string& path, const ReadOptions& opt, const CodecHost& host) {
    try {
        // Keep colour and alpha as stored: OpenImageIO would otherwise
        // premultiply PNG/TIFF colour by alpha (in the encoded space).
        OIIO::ImageSpec config;
        config.attribute("oiio:UnassociatedAlpha", 1);
        auto in = OIIO::ImageInput::open(path, &config);
        if (!in) return fileError(path, "not a readable image file (" + OIIO::geterror() + ")");
        in->threads(opt.threads == 1 ? 1 : std::max(0, opt.threads));
        Decoded d;
        LoadedImage& out = d.loaded;
        for (int k = 0; k < kMaxListedParts && in->seek_subimage(k, 0); ++k) {
            const OIIO::ImageSpec& ps = in->spec();
            out.parts.push_back({ps.get_string_attribute("oiio:subimagename"), ps.width, ps.height, ps.nchannels});
        }
        const int part = opt.part;
        if (auto s = checkPart(path, part, static_cast<int>(out.parts.size())); !s) return s.error();
        if (!in->seek_subimage(part, 0)) return fileError(path, "cannot read part " + std::to_string(part));
        const OIIO::ImageSpec& spec = in->spec();
        if (auto s = checkSpec(path, spec); !s) return s.error();
        std::vector<std::string> names;
        for (int c = 0; c < spec.nchannels; ++c) names.emplace_back(spec.channel_name(c));
        auto plan = planChannels(path, names, spec.alpha_channel);
        if (!plan) return plan.error();

        ClaimedSize claim;
        claim.format = in->format_name();
        std::string compression = lowerCase(spec.get_string_attribute("compression"));
        claim.compression = compression.substr(0, compression.find(':'));  // "zip:4" -> "zip"
        claim.width = spec.width;
        claim.height = spec.height;
        claim.nativeBytes = static_cast<double>(spec.image_bytes(true));
        claim.tileWidth = spec.tile_width;
        claim.tileHeight = spec.tile_height;
        claim.channels = plan->alpha >= 0 ? 4 : 3;
        if (auto s = host.checkClaimedSize(path, claim); !s) return s.error();

        out.part = part;
        out.image.allocateForOverwrite(spec.width, spec.height, claim.channels);  // every value is read into it
        if (auto s = readPixels(path, *in, *plan, out.image); !s) return s.error();
        for (const OIIO::ParamValue& p : spec.extra_attribs)
            if (p.type() == OIIO::TypeString) out.metadata[p.name().string()] = p.get_string();
        out.format = in->format_name();
        out.bitsPerChannel = spec.get_int_attribute("oiio:BitsPerSample", static_cast<int>(spec.format.size() * 8));
        out.envmapLayout = textureLayout(spec);
        out.iblLayout = parseLayout(spec.get_string_attribute("ibl:layout"));
        d.integer = !spec.channelformat(plan->rgb[0]).is_floating_point();
        in->close();
        return d;
    } catch (const std::bad_alloc&) {
        return fileError(path, "out of memory reading the image");
    } catch (const std::exception& e) {
        return fileError(path, std::string("cannot read (") + e.what() + ")");
    }
}

// ---- writing ------------------------------------------------------------------

// The writer's output: CheckedFd behind OpenImageIO's IOProxy.
class CheckedFileProxy final : public OIIO::Filesystem::IOProxy {
public:
    explicit CheckedFileProxy(CheckedFd& fd) : IOProxy("temporary file", Write), fd_(fd) {}
    const char* proxytype() const override { return "ibl-checked-file"; }
    size_t write(const void* buf, size_t size) override {
        const size_t n = pwrite(buf, size, m_pos);
        m_pos += static_cast<int64_t>(n);
        return n;
    }
    size_t pwrite(const void* buf, size_t size, int64_t offset) override {
        if (!fd_.pwrite(buf, size, static_cast<std::uint64_t>(offset))) {
            if (!failed_) error(std::strerror(fd_.failure()));
            failed_ = true;
            return 0;
        }
        return size;
    }
    size_t read(void* buf, size_t size) override {
        const size_t n = pread(buf, size, m_pos);
        m_pos += static_cast<int64_t>(n);
        return n;
    }
    size_t pread(void* buf, size_t size, int64_t offset) override {
        return fd_.pread(buf, size, static_cast<std::uint64_t>(offset));
    }
    size_t size() const override { return static_cast<size_t>(fd_.fileSize()); }

private:
    CheckedFd& fd_;
    bool failed_ = false;
};

Status writeOiio(CheckedFd& fd, const std::string& format, const EncodePart& p, const std::string& displayColorspace,
                 int threads) {
    try {
        // The proxy outlives the writer: on an early return the ImageOutput's
        // destructor still closes the file through it.
        CheckedFileProxy proxy(fd);
        auto out = OIIO::ImageOutput::create(format);
        if (!out) return makeError("no OpenImageIO writer for " + format);
        if (!out->supports("ioproxy")) return makeError("the OpenImageIO writer for " + format + " cannot write through a checked file");
        out->threads(threads == 1 ? 1 : std::max(0, threads));
        // Written problems come first: a short write makes the writer fail
        // with a vaguer message ("PNG library error").
        auto failed = [&](const std::string& why) {
            if (fd.failure()) return makeError(std::string("cannot write (") + std::strerror(fd.failure()) + ")");
            return makeError(oneLine(why));
        };
        const bool png = format == "png";
        const bool png16 = png && p.words != nullptr;  // linear data, 16 bits
        const OIIO::TypeDesc pngType = png16 ? OIIO::TypeUInt16 : OIIO::TypeUInt8;
        OIIO::ImageSpec spec(p.view.width, p.view.height, p.fileChannels, png ? pngType : OIIO::TypeFloat);
        for (const auto& [key, value] : p.attributes) spec.attribute(key, value);
        if (png) {
            spec.attribute("oiio:ColorSpace", png16 ? std::string("Linear") : displayColorspace);
            if (p.fileChannels == 4) spec.attribute("oiio:UnassociatedAlpha", 1);  // store alpha as is
        }
        out->set_ioproxy(&proxy);
        if (!out->open("temporary file", spec)) return failed(out->geterror());
        const ImageView& v = p.view;
        if (png) {
            const std::size_t rowValues = static_cast<std::size_t>(v.width) * v.channels;
            const int rows = chunkRows(static_cast<int>(rowValues * pngType.size()));
            for (int y = 0; y < v.height; y += rows) {
                const int y1 = std::min(v.height, y + rows);
                const void* data = png16 ? static_cast<const void*>(p.words + rowValues * y)
                                         : static_cast<const void*>(p.bytes + rowValues * y);
                if (!out->write_scanlines(y, y1, 0, pngType, data)) return failed(out->geterror());
                if (fd.failure()) return failed({});
            }
        } else {
            // Rows as they are; xstride skips an alpha channel HDR cannot store.
            const OIIO::stride_t xstride = v.channels * sizeof(float);
            const int rows = chunkRows(v.width * p.fileChannels * 4);
            for (int y = 0; y < v.height; y += rows) {
                const int y1 = std::min(v.height, y + rows);
                if (!out->write_scanlines(y, y1, 0, OIIO::TypeFloat, v.row(y), xstride)) return failed(out->geterror());
                if (fd.failure()) return failed({});
            }
        }
        if (!out->close()) return failed(out->geterror());
        out.reset();
        if (fd.failure()) return failed({});
        return okStatus();
    } catch (const std::exception& e) {
        return makeError(std::string("cannot write (") + e.what() + ")");
    }
}

// ---- labels -------------------------------------------------------------------

const char* const kFont = "DejaVuSans";  // fonts-dejavu-core; without it nothing is drawn

void drawLabels(Image& img, const std::vector<TextLabel>& labels) {
    OIIO::ImageBuf buf(OIIO::ImageSpec(img.width, img.height, img.channels, OIIO::TypeDesc::FLOAT), img.pixels.data());
    const float ink[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    for (const TextLabel& l : labels) {
        const auto align = l.align == TextLabel::Align::left    ? OIIO::ImageBufAlgo::TextAlignX::Left
                           : l.align == TextLabel::Align::right ? OIIO::ImageBufAlgo::TextAlignX::Right
                                                                : OIIO::ImageBufAlgo::TextAlignX::Center;
        OIIO::ImageBufAlgo::render_text(buf, l.x, l.y, l.text, l.size, kFont, OIIO::cspan<float>(ink, std::min(img.channels, 4)), align);
    }
    (void)buf.geterror();  // a missing font is not an error of the picture
}

const OiioCodec kCodec{kOiioCodecAbi, &readOiio, &writeOiio, &drawLabels};

}  // namespace
}  // namespace ibl::detail

extern "C" __attribute__((visibility("default"))) const ibl::detail::OiioCodec* ibl_oiio_codec() {
    return &ibl::detail::kCodec;
}
