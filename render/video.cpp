#include "video.h"

#include <algorithm>
#include <cstring>
#include <mutex>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/dict.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

namespace impulse::render {

namespace {

// av_err2str is a C99 compound literal, which C++ does not have.
std::string av_error(int err) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    if (av_strerror(err, buf, sizeof buf) < 0) return "libav error " + std::to_string(err);
    return buf;
}

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
    throw RenderError("video " + path.string() + ": " + what);
}
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, int err) {
    fail(path, what + ": " + av_error(err));
}

struct CodecFree {
    void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameFree {
    void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketFree {
    void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct SwsFree {
    void operator()(SwsContext* s) const { sws_freeContext(s); }
};
struct InputFree {
    void operator()(AVFormatContext* f) const { avformat_close_input(&f); }
};
// avformat_free_context leaves the AVIOContext open: the muxer never owns the file.
struct OutputFree {
    void operator()(AVFormatContext* f) const {
        if (f->pb && !(f->oformat->flags & AVFMT_NOFILE)) avio_closep(&f->pb);
        avformat_free_context(f);
    }
};
// av_dict_set needs the address of the pointer, which unique_ptr does not expose.
struct Dict {
    AVDictionary* d = nullptr;
    Dict() = default;
    Dict(const Dict&) = delete;
    Dict& operator=(const Dict&) = delete;
    ~Dict() { av_dict_free(&d); }
};

using CodecPtr = std::unique_ptr<AVCodecContext, CodecFree>;
using FramePtr = std::unique_ptr<AVFrame, FrameFree>;
using PacketPtr = std::unique_ptr<AVPacket, PacketFree>;
using SwsPtr = std::unique_ptr<SwsContext, SwsFree>;

// BT.709 in limited ("TV") range for every movie: it is what browsers and players assume for
// untagged HD-sized H.264, and the stream is tagged with it too, so none of them has to guess.
// swscale's own default would be BT.601, which shifts reds and greens visibly when a player
// decodes with 709. The encoder's own conversion (rgba_to_yuv420) and the decoder below use the
// same matrix, so round trips stay close.
constexpr int kSwsMatrix = SWS_CS_ITU709;
constexpr AVColorSpace kColorSpace = AVCOL_SPC_BT709;
constexpr AVColorPrimaries kPrimaries = AVCOL_PRI_BT709;
constexpr AVColorTransferCharacteristic kTransfer = AVCOL_TRC_BT709;
constexpr AVColorRange kRange = AVCOL_RANGE_MPEG;
// rgba_to_yuv420 averages each 2x2 block, so a chroma sample sits at the block's centre; the
// stream says so (H.264's default is "left", and a player honouring it shifts chroma by half a
// pixel).
constexpr AVChromaLocation kChromaSite = AVCHROMA_LOC_CENTER;

// swscale's 16.16 fixed-point defaults: no brightness change, unit contrast and saturation.
constexpr int kBrightness = 0, kContrast = 1 << 16, kSaturation = 1 << 16;

// The decoding conversion runs at equal size, so the filter only decides how chroma is
// upsampled. SWS_POINT repeats each chroma row, which puts coloured fringes on the top or bottom
// edge of every disk; bilinear interpolates the rows too.
constexpr int kSwsFlags = SWS_BILINEAR;

// swscale's x86 code works in blocks of pixels and strays past the end of a tightly packed row:
// measured with a guard page on FFmpeg 5.1, yuv420p -> RGBA writes past the destination (heap
// corruption) whenever width % 16 >= 8. Rows padded to 64 bytes (16 pixels) keep it inside
// memory we own.
constexpr int kRowAlign = 64;

// libx264 and the mp4 muxer report a dozen AV_LOG_INFO lines per movie (CPU flags, option
// string, statistics), which would bury the simulator's own stderr; failures reach the caller as
// RenderError anyway. Only libav's untouched default is lowered, so a program that chose a level
// keeps it.
void quiet_libav_once() {
    static std::once_flag once;
    std::call_once(once, [] {
        if (av_log_get_level() == AV_LOG_INFO) av_log_set_level(AV_LOG_WARNING);
    });
}

// What a movie says its frame rate is: the mp4 demuxer derives avg_frame_rate from the sample
// table; r_frame_rate (guessed by avformat_find_stream_info) stands in when that is missing.
// {0, 1} when neither is known.
AVRational stream_frame_rate(const AVStream* stream) {
    if (stream->avg_frame_rate.num > 0 && stream->avg_frame_rate.den > 0)
        return stream->avg_frame_rate;
    if (stream->r_frame_rate.num > 0 && stream->r_frame_rate.den > 0) return stream->r_frame_rate;
    return AVRational{0, 1};
}


// Opens `tmp` for the muxer of `fmt` and writes the mp4 header with faststart, which moves the
// index (moov) in front of the data when the trailer is written, so a browser can start playing
// before it has the whole file.
void open_mp4_output(AVFormatContext* fmt, const std::filesystem::path& tmp) {
    int err = avio_open(&fmt->pb, tmp.string().c_str(), AVIO_FLAG_WRITE);
    if (err < 0) fail(tmp, "cannot open for writing", err);
    Dict opts;
    av_dict_set(&opts.d, "movflags", "+faststart", 0);
    err = avformat_write_header(fmt, &opts.d);
    if (err < 0) fail(tmp, "cannot write the mp4 header", err);
    if (av_dict_count(opts.d) != 0) fail(tmp, "the mp4 muxer did not accept movflags=+faststart");
}
// BT.709 limited range in 16-bit fixed point, scaled from full-range RGB: Y = 16 + 219 (Kr R +
// Kg G + Kb B) / 255, Cb and Cr = 128 + 224 (B - Y') / (2 (1 - Kb)) / 255 and the same with R
// and Kr. Rounded to the nearest integer, so a flat colour converts to the value the closed
// form gives (up to a tie).
namespace yuv709 {
constexpr double kKr = 0.2126, kKb = 0.0722, kKg = 1 - kKr - kKb;
constexpr int kBits = 16;
constexpr int fixed(double v) { return static_cast<int>(v * (1 << kBits) + (v < 0 ? -0.5 : 0.5)); }
constexpr double kYs = 219.0 / 255, kCs = 224.0 / 255;
constexpr int kYR = fixed(kYs * kKr), kYG = fixed(kYs * kKg), kYB = fixed(kYs * kKb);
constexpr int kUR = fixed(-kCs * kKr / (2 * (1 - kKb))), kUG = fixed(-kCs * kKg / (2 * (1 - kKb))),
              kUB = fixed(kCs / 2);
constexpr int kVR = fixed(kCs / 2), kVG = fixed(-kCs * kKg / (2 * (1 - kKr))),
              kVB = fixed(-kCs * kKb / (2 * (1 - kKr)));
constexpr int kYOffset = (16 << kBits) + (1 << (kBits - 1));
// Chroma is computed from the sum of a 2x2 block, hence two more bits.
constexpr int kCOffset = (128 << (kBits + 2)) + (1 << (kBits + 1));

// One row of Y. Plain loops over bytes, so that the compiler can vectorise them (it does: this
// file is compiled with -ftree-vectorize, see render/CMakeLists.txt).
inline void luma_row(const std::uint8_t* __restrict p, std::uint8_t* __restrict y, int w) {
    for (int x = 0; x < w; ++x)
        y[x] = static_cast<std::uint8_t>((kYR * p[4 * x] + kYG * p[4 * x + 1] + kYB * p[4 * x + 2] + kYOffset) >>
                                         kBits);
}

// One row of U and V from rows p0 and p1: each sample from the average of its 2x2 block.
inline void chroma_row(const std::uint8_t* __restrict p0, const std::uint8_t* __restrict p1,
                       std::uint8_t* __restrict u, std::uint8_t* __restrict v, int half_w) {
    for (int x = 0; x < half_w; ++x) {
        const int r = p0[8 * x] + p0[8 * x + 4] + p1[8 * x] + p1[8 * x + 4];
        const int g = p0[8 * x + 1] + p0[8 * x + 5] + p1[8 * x + 1] + p1[8 * x + 5];
        const int b = p0[8 * x + 2] + p0[8 * x + 6] + p1[8 * x + 2] + p1[8 * x + 6];
        u[x] = static_cast<std::uint8_t>((kUR * r + kUG * g + kUB * b + kCOffset) >> (kBits + 2));
        v[x] = static_cast<std::uint8_t>((kVR * r + kVG * g + kVB * b + kCOffset) >> (kBits + 2));
    }
}
}  // namespace yuv709
}  // namespace

void rgba_to_yuv420(const Image& image, std::uint8_t* y, int y_stride, std::uint8_t* u, std::uint8_t* v,
                    int uv_stride) {
    const int w = image.width, h = image.height;
    if (w <= 0 || h <= 0 || w % 2 != 0 || h % 2 != 0 ||
        image.rgba.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4)
        throw RenderError("rgba_to_yuv420 needs a whole image of positive, even width and height, got " +
                          std::to_string(w) + "x" + std::to_string(h));
    if (y_stride < w || uv_stride < w / 2) throw RenderError("rgba_to_yuv420: a plane's stride is below its width");
    for (int row = 0; row < h; row += 2) {
        const std::uint8_t* p0 = image.pixel(0, row);
        const std::uint8_t* p1 = image.pixel(0, row + 1);
        std::uint8_t* y0 = y + static_cast<std::ptrdiff_t>(row) * y_stride;
        yuv709::luma_row(p0, y0, w);
        yuv709::luma_row(p1, y0 + y_stride, w);
        const std::ptrdiff_t c = static_cast<std::ptrdiff_t>(row / 2) * uv_stride;
        yuv709::chroma_row(p0, p1, u + c, v + c, w / 2);
    }
}

struct VideoEncoder::Impl {
    enum class State { Open, Finished, Failed };

    std::filesystem::path path, tmp;
    int width = 0, height = 0;
    std::unique_ptr<AVFormatContext, OutputFree> fmt;
    AVStream* stream = nullptr;  // owned by fmt
    CodecPtr codec;
    FramePtr frame;
    PacketPtr packet;
    std::int64_t count = 0;
    State state = State::Open;
    bool tmp_created = false;

    Impl() = default;
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;

    ~Impl() {
        if (state == State::Finished) return;
        // Closed before it is removed: not every platform removes an open file, and nothing may
        // flush into it afterwards.
        codec.reset();
        fmt.reset();
        if (tmp_created) {
            std::error_code ec;
            std::filesystem::remove(tmp, ec);
        }
    }

    void open(const std::filesystem::path& final_path, int w, int h, const VideoOptions& o) {
        path = final_path;
        tmp = final_path;
        tmp += ".tmp";
        width = w;
        height = h;
        if (w <= 0 || h <= 0 || w % 2 != 0 || h % 2 != 0)
            fail(path, "yuv420p needs a positive, even width and height, got " + std::to_string(w) +
                           "x" + std::to_string(h));
        if (o.fps <= 0) fail(path, "fps must be positive, got " + std::to_string(o.fps));
        if (o.threads < 0) fail(path, "threads must be 0 (automatic) or more");
        quiet_libav_once();

        const AVCodec* encoder = avcodec_find_encoder_by_name("libx264");
        if (!encoder) fail(path, "this FFmpeg has no libx264 encoder");

        AVFormatContext* raw = nullptr;
        // The muxer is named because "<path>.tmp" says nothing about the format.
        int err = avformat_alloc_output_context2(&raw, nullptr, "mp4", tmp.string().c_str());
        if (err < 0 || !raw)
            fail(tmp, "cannot set up the mp4 muxer", err < 0 ? err : AVERROR(ENOMEM));
        fmt.reset(raw);

        stream = avformat_new_stream(fmt.get(), nullptr);
        if (!stream) fail(tmp, "cannot add a video stream", AVERROR(ENOMEM));

        codec.reset(avcodec_alloc_context3(encoder));
        if (!codec) fail(path, "cannot allocate the libx264 context", AVERROR(ENOMEM));
        codec->width = w;
        codec->height = h;
        codec->pix_fmt = AV_PIX_FMT_YUV420P;
        codec->time_base = AVRational{1, o.fps};
        codec->framerate = AVRational{o.fps, 1};
        codec->sample_aspect_ratio = AVRational{1, 1};
        // A keyframe every two seconds: seeking in a browser lands close enough, and flat frames
        // make I-frames cheap.
        codec->gop_size = 2 * o.fps;
        codec->thread_count = o.threads;
        codec->colorspace = kColorSpace;
        codec->color_primaries = kPrimaries;
        codec->color_trc = kTransfer;
        codec->color_range = kRange;
        codec->chroma_sample_location = kChromaSite;
        // MP4 keeps SPS/PPS in the avcC box rather than in front of every keyframe.
        if (fmt->oformat->flags & AVFMT_GLOBALHEADER) codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;

        if (o.preset && *o.preset) {
            err = av_opt_set(codec->priv_data, "preset", o.preset, 0);
            if (err < 0) fail(path, std::string("libx264 preset \"") + o.preset + "\"", err);
        }
        if (o.tune && *o.tune) {
            err = av_opt_set(codec->priv_data, "tune", o.tune, 0);
            if (err < 0) fail(path, std::string("libx264 tune \"") + o.tune + "\"", err);
        }
        if (o.x264_params && *o.x264_params) {
            err = av_opt_set(codec->priv_data, "x264-params", o.x264_params, 0);
            if (err < 0) fail(path, std::string("libx264 options \"") + o.x264_params + "\"", err);
        }
        err = av_opt_set_double(codec->priv_data, "crf", o.crf, 0);
        if (err < 0) fail(path, "libx264 crf " + std::to_string(o.crf), err);

        // An unknown preset name only shows up here, so the message repeats the settings.
        err = avcodec_open2(codec.get(), encoder, nullptr);
        if (err < 0)
            fail(path,
                 std::string("cannot open libx264 (preset \"") + (o.preset ? o.preset : "") +
                     "\", crf " + std::to_string(o.crf) + ")",
                 err);

        err = avcodec_parameters_from_context(stream->codecpar, codec.get());
        if (err < 0) fail(path, "cannot copy the codec parameters to the stream", err);
        // The muxer may pick a finer time base in avformat_write_header; packets are rescaled to
        // whatever it chose.
        stream->time_base = codec->time_base;
        stream->avg_frame_rate = codec->framerate;
        stream->sample_aspect_ratio = codec->sample_aspect_ratio;

        frame.reset(av_frame_alloc());
        packet.reset(av_packet_alloc());
        if (!frame || !packet) fail(path, "cannot allocate a frame", AVERROR(ENOMEM));
        frame->format = AV_PIX_FMT_YUV420P;
        frame->width = w;
        frame->height = h;
        frame->colorspace = kColorSpace;
        frame->color_primaries = kPrimaries;
        frame->color_trc = kTransfer;
        frame->color_range = kRange;
        frame->chroma_location = kChromaSite;
        err = av_frame_get_buffer(frame.get(), 0);
        if (err < 0) fail(path, "cannot allocate a frame", err);

        tmp_created = true;  // from here on removed if anything fails (a file not made is no harm)
        open_mp4_output(fmt.get(), tmp);
    }

    void check_open(const char* what) const {
        if (state == State::Finished) fail(path, std::string(what) + " after finish()");
        if (state == State::Failed)
            fail(path, std::string(what) + " after an earlier encoder error");
    }

    // Any libav failure leaves the encoder in an unknown state, so every later call refuses
    // rather than writing a movie with holes in it.
    template <class F>
    void guarded(F&& f) {
        try {
            std::forward<F>(f)();
        } catch (...) {
            state = State::Failed;
            throw;
        }
    }

    void make_writable() {
        // The encoder may still hold a reference to the previous frame's buffers.
        const int err = av_frame_make_writable(frame.get());
        if (err < 0) fail(path, "cannot make the frame writable", err);
    }

    // Sends one frame (nullptr: flush) and writes every packet the encoder has ready.
    void encode(AVFrame* f) {
        int err = avcodec_send_frame(codec.get(), f);
        if (err < 0) fail(path, f ? "libx264 refused a frame" : "cannot flush libx264", err);
        for (;;) {
            err = avcodec_receive_packet(codec.get(), packet.get());
            if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return;
            if (err < 0) fail(path, "libx264 failed to encode", err);
            // Constant frame rate: each frame lasts one tick, which also gives the last frame its
            // length in the mp4 sample table.
            if (packet->duration <= 0) packet->duration = 1;
            av_packet_rescale_ts(packet.get(), codec->time_base, stream->time_base);
            packet->stream_index = stream->index;
            // Takes the packet's reference, leaving it blank for the next receive.
            err = av_interleaved_write_frame(fmt.get(), packet.get());
            if (err < 0) fail(tmp, "cannot write a packet", err);
        }
    }

    void submit() {
        frame->pts = count;
        encode(frame.get());
        ++count;
    }

    void add(const Image& image) {
        check_open("add()");
        if (image.width != width || image.height != height ||
            image.rgba.size() != static_cast<std::size_t>(width) * height * 4)
            fail(path, "frame is " + std::to_string(image.width) + "x" +
                           std::to_string(image.height) + ", the movie is " +
                           std::to_string(width) + "x" + std::to_string(height));
        guarded([&] {
            make_writable();
            rgba_to_yuv420(image, frame->data[0], frame->linesize[0], frame->data[1], frame->data[2],
                           frame->linesize[1]);
            submit();
        });
    }

    void add_yuv(const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, int y_stride,
                 int uv_stride) {
        check_open("add_yuv()");
        if (!y || !u || !v) fail(path, "add_yuv() needs all three planes");
        guarded([&] {
            make_writable();
            const std::uint8_t* planes[3] = {y, u, v};
            for (int p = 0; p < 3; ++p) {
                const int w = p == 0 ? width : width / 2;
                const int h = p == 0 ? height : height / 2;
                const int stride = p == 0 ? (y_stride > 0 ? y_stride : w) : (uv_stride > 0 ? uv_stride : w);
                for (int row = 0; row < h; ++row)
                    std::memcpy(
                        frame->data[p] + static_cast<std::ptrdiff_t>(row) * frame->linesize[p],
                        planes[p] + static_cast<std::ptrdiff_t>(row) * stride,
                        static_cast<std::size_t>(w));
            }
            submit();
        });
    }

    void finish() {
        if (state == State::Finished) return;
        check_open("finish()");
        guarded([&] {
            encode(nullptr);
            int err = av_write_trailer(fmt.get());
            if (err < 0) fail(tmp, "cannot write the mp4 trailer", err);
            // Closing flushes the last buffered bytes, so a full disk shows up here.
            err = avio_closep(&fmt->pb);
            if (err < 0) fail(tmp, "cannot close", err);
            std::error_code ec;
            std::filesystem::rename(tmp, path, ec);
            if (ec) fail(path, "cannot rename " + tmp.string() + " into place: " + ec.message());
        });
        state = State::Finished;
        frame.reset();
        packet.reset();
        codec.reset();
        fmt.reset();
    }
};

VideoEncoder::VideoEncoder(const std::filesystem::path& path, int width, int height,
                           const VideoOptions& options)
    : impl_(std::make_unique<Impl>()) {
    // If open() throws, impl_ is still destroyed, and ~Impl removes a half-made temporary file.
    impl_->open(path, width, height, options);
}

VideoEncoder::~VideoEncoder() = default;

void VideoEncoder::add(const Image& frame) { impl_->add(frame); }

void VideoEncoder::add_yuv(const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, int y_stride,
                           int uv_stride) {
    impl_->add_yuv(y, u, v, y_stride, uv_stride);
}

void VideoEncoder::finish() { impl_->finish(); }

std::int64_t VideoEncoder::frames() const { return impl_->count; }

namespace {

// One part of a movie being joined: its demuxer, the video stream that gets copied, and that
// stream's first packet, read while the part is checked.
struct ConcatPart {
    std::filesystem::path path;
    std::unique_ptr<AVFormatContext, InputFree> fmt;
    AVStream* stream = nullptr;  // owned by fmt; nullptr: a movie without frames
    PacketPtr first;             // nullptr: the stream has no packets
};

// The part's next packet of its video stream; false at the end.
bool read_video_packet(ConcatPart& part, AVPacket* packet) {
    for (;;) {
        const int err = av_read_frame(part.fmt.get(), packet);
        if (err == AVERROR_EOF) return false;
        if (err < 0) fail(part.path, "cannot read a packet", err);
        if (packet->stream_index == part.stream->index) {
            if (packet->pts == AV_NOPTS_VALUE || packet->dts == AV_NOPTS_VALUE)
                fail(part.path, "cannot join: a packet has no timestamp");
            return true;
        }
        av_packet_unref(packet);
    }
}

ConcatPart open_part(const std::filesystem::path& path) {
    ConcatPart part;
    part.path = path;
    AVFormatContext* raw = nullptr;
    // On failure avformat_open_input frees the context itself.
    int err = avformat_open_input(&raw, path.string().c_str(), nullptr, nullptr);
    if (err < 0) fail(path, "cannot open", err);
    part.fmt.reset(raw);
    // Not strictly needed for mp4 (the header has size, codec and avcC), but it fills in what
    // only the bitstream says (pixel format, profile, reorder delay), so the joined movie's
    // parameters are as complete as a remux by the ffmpeg tool. Probed packets stay buffered
    // and come back from av_read_frame.
    err = avformat_find_stream_info(part.fmt.get(), nullptr);
    if (err < 0) fail(path, "cannot read the stream information", err);
    // A VideoEncoder finished without a single frame leaves an mp4 whose track has no samples,
    // and the demuxer drops such a track: a resumed run stopped before its first snapshot. It
    // adds nothing to the movie, so it is skipped rather than refused.
    if (part.fmt->nb_streams == 0) return part;
    const int index = av_find_best_stream(part.fmt.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    if (index < 0) fail(path, "no video stream", index);
    part.stream = part.fmt->streams[index];
    // VideoEncoder writes nothing else; anything else a part might have is dropped unread.
    for (unsigned k = 0; k < part.fmt->nb_streams; ++k)
        if (static_cast<int>(k) != index) part.fmt->streams[k]->discard = AVDISCARD_ALL;

    part.first.reset(av_packet_alloc());
    if (!part.first) fail(path, "cannot allocate a packet", AVERROR(ENOMEM));
    if (!read_video_packet(part, part.first.get())) {
        part.first.reset();
        return part;
    }
    // A part that began mid-GOP would show its first frames decoded against the previous
    // part's pictures.
    if (!(part.first->flags & AV_PKT_FLAG_KEY))
        fail(path, "cannot join: the part does not start with a key frame");
    return part;
}

std::string size_text(const AVCodecParameters* par) {
    return std::to_string(par->width) + "x" + std::to_string(par->height);
}
std::string rate_text(AVRational rate) {
    return rate.den == 1 ? std::to_string(rate.num)
                         : std::to_string(rate.num) + "/" + std::to_string(rate.den);
}

// Refuses a part that cannot be stream-copied after the first one: the joined movie has a
// single track with the first part's parameters, and a player applies them to every packet.
void check_joinable(const ConcatPart& first, const ConcatPart& part) {
    const AVCodecParameters* a = first.stream->codecpar;
    const AVCodecParameters* b = part.stream->codecpar;
    const std::string against = " (the first part, " + first.path.string() + ", has ";
    if (b->codec_id != a->codec_id)
        fail(part.path, std::string("cannot join: codec ") + avcodec_get_name(b->codec_id) +
                            against + avcodec_get_name(a->codec_id) + ")");
    if (b->width != a->width || b->height != a->height)
        fail(part.path, "cannot join: size " + size_text(b) + against + size_text(a) + ")");
    const AVRational rate_a = stream_frame_rate(first.stream);
    const AVRational rate_b = stream_frame_rate(part.stream);
    if (av_cmp_q(rate_a, rate_b) != 0)
        fail(part.path,
             "cannot join: " + rate_text(rate_b) + " frames/s" + against + rate_text(rate_a) + ")");
    // MP4 keeps H.264's SPS/PPS once per track (avcC), not in the packets, and every part's
    // encoder wrote its own. Parts from identical encoder settings have byte-identical avcC, so
    // the first part's serves them all; a difference means different settings (preset, profile,
    // size in macroblocks...), and this part's packets would be decoded with parameter sets
    // they were not encoded for: garbage or a decoder error rather than a clean failure here.
    if (b->extradata_size != a->extradata_size ||
        (a->extradata_size > 0 &&
         std::memcmp(a->extradata, b->extradata, static_cast<std::size_t>(a->extradata_size)) != 0))
        fail(part.path,
             "cannot join: its codec headers (H.264 SPS/PPS) differ from those of the "
             "first part, " +
                 first.path.string() + " (made with other encoder settings?)");
}

// Removes the temporary movie unless it was renamed into place. Declared before the muxer that
// writes it, so the muxer is closed first: not every platform removes an open file.
struct TmpFile {
    std::filesystem::path path;
    bool keep = false;
    explicit TmpFile(std::filesystem::path p) : path(std::move(p)) {}
    TmpFile(const TmpFile&) = delete;
    TmpFile& operator=(const TmpFile&) = delete;
    ~TmpFile() {
        if (keep) return;
        std::error_code ec;
        std::filesystem::remove(path, ec);
    }
};

// Every part opened and checked, up to its first packet, before the output exists, so a part
// that does not fit costs nothing and leaves nothing behind. Parts without frames are left out.
std::vector<ConcatPart> open_parts(const std::vector<std::filesystem::path>& parts,
                                   const std::filesystem::path& out) {
    std::vector<ConcatPart> inputs;
    inputs.reserve(parts.size());
    for (const auto& p : parts) {
        ConcatPart part = open_part(p);
        if (part.stream) inputs.push_back(std::move(part));
    }
    if (inputs.empty())
        fail(out, "none of the " + std::to_string(parts.size()) + " parts has any frames");
    const ConcatPart& first = inputs.front();
    if (stream_frame_rate(first.stream).num <= 0)
        fail(first.path, "cannot join: the frame rate is unknown");
    for (std::size_t k = 1; k < inputs.size(); ++k) check_joinable(first, inputs[k]);
    return inputs;
}

// The mp4 muxer on `tmp` with one video track of the first part's parameters, its header
// written; the track into `stream` (owned by the muxer).
std::unique_ptr<AVFormatContext, OutputFree> open_joined_output(const std::filesystem::path& tmp,
                                                                const ConcatPart& first,
                                                                AVStream*& stream) {
    std::unique_ptr<AVFormatContext, OutputFree> fmt;
    {
        AVFormatContext* raw = nullptr;
        // The muxer is named because "<out>.tmp" says nothing about the format.
        const int err = avformat_alloc_output_context2(&raw, nullptr, "mp4", tmp.string().c_str());
        if (err < 0 || !raw)
            fail(tmp, "cannot set up the mp4 muxer", err < 0 ? err : AVERROR(ENOMEM));
        fmt.reset(raw);
    }
    stream = avformat_new_stream(fmt.get(), nullptr);
    if (!stream) fail(tmp, "cannot add a video stream", AVERROR(ENOMEM));
    const int err = avcodec_parameters_copy(stream->codecpar, first.stream->codecpar);
    if (err < 0) fail(tmp, "cannot copy the codec parameters", err);
    // The input's tag is the mp4 demuxer's ("avc1"); 0 lets the muxer choose its own.
    stream->codecpar->codec_tag = 0;
    // The muxer may pick a finer time base in avformat_write_header; packets are rescaled to
    // whatever it chose.
    stream->time_base = first.stream->time_base;
    stream->avg_frame_rate = stream_frame_rate(first.stream);
    stream->sample_aspect_ratio = first.stream->sample_aspect_ratio;
    open_mp4_output(fmt.get(), tmp);
    return fmt;
}

// How far dts runs behind pts at the start of each part (its B-frame reorder delay; the first
// packet is the key frame, shown first), in the output time base. x264 only delays dts once it
// has seen as many frames as its B-frame delay, so with "medium" a part of a single frame has
// dts == pts while longer parts run two frames behind. Moving dts by the same amount as pts
// would then leave a hole in the decode timeline after such a part (mp4 stores durations as dts
// differences: the frame before it would last three frames, and the frame rate read back would
// be off), or, before a longer part, make dts go backwards, which the muxer refuses. So every
// part's dts are moved to the largest delay: dts only ever move earlier, never past their pts,
// and the decode timeline runs on without gaps.
std::vector<std::int64_t> dts_delays(const std::vector<ConcatPart>& inputs, AVRational out_tb) {
    std::vector<std::int64_t> delays;
    for (const ConcatPart& part : inputs)
        delays.push_back(part.first ? av_rescale_q(part.first->pts - part.first->dts,
                                                   part.stream->time_base, out_tb)
                                    : 0);
    return delays;
}

// Where the joined movie stands, in the output time base: where the next part begins (the end
// of everything written so far) and the last decode timestamp, which the muxer needs strictly
// increasing.
struct JoinCursor {
    std::int64_t next_start = 0;
    std::int64_t last_dts = AV_NOPTS_VALUE;
};

// Copies one part's packets, shifted to start where the movie so far ends and their dts
// `dts_lead` earlier (see dts_delays).
void copy_part(ConcatPart& part, AVFormatContext* fmt, const AVStream* stream, AVRational rate,
               std::int64_t dts_lead, AVPacket* packet, const std::filesystem::path& tmp,
               JoinCursor& at) {
    const AVRational in_tb = part.stream->time_base;
    const AVRational out_tb = stream->time_base;
    // One frame in the part's time base, for a packet that comes without a duration.
    const std::int64_t frame_ticks = std::max<std::int64_t>(av_rescale_q(1, av_inv_q(rate), in_tb), 1);
    // The key frame is presented first (x264 starts every movie with a closed GOP), so its pts
    // is where the part begins.
    const std::int64_t start = part.first->pts;
    std::int64_t end = at.next_start;
    av_packet_move_ref(packet, part.first.get());
    do {
        if (packet->duration <= 0) packet->duration = frame_ticks;
        packet->pts -= start;
        packet->dts -= start;
        av_packet_rescale_ts(packet, in_tb, out_tb);
        packet->pts += at.next_start;
        packet->dts += at.next_start - dts_lead;
        // Cannot happen with VideoEncoder's parts (see dts_delays); the muxer's own message
        // would not say which part it was.
        if (at.last_dts != AV_NOPTS_VALUE && packet->dts <= at.last_dts)
            fail(part.path, "cannot join: its decode timestamps would overlap the previous part's");
        at.last_dts = packet->dts;
        // With B-frames the last packet read is not the last one shown, hence the maximum.
        end = std::max(end, packet->pts + packet->duration);
        packet->stream_index = stream->index;
        packet->pos = -1;
        // Takes the packet's reference, leaving it blank for the next read.
        const int err = av_interleaved_write_frame(fmt, packet);
        if (err < 0) fail(tmp, "cannot write a packet", err);
    } while (read_video_packet(part, packet));
    at.next_start = end;
}

// The trailer written and the file closed; closing flushes the last buffered bytes, so a full
// disk shows up here.
void close_joined_output(AVFormatContext* fmt, const std::filesystem::path& tmp) {
    int err = av_write_trailer(fmt);
    if (err < 0) fail(tmp, "cannot write the mp4 trailer", err);
    err = avio_closep(&fmt->pb);
    if (err < 0) fail(tmp, "cannot close", err);
}

}  // namespace

void concat_movies(const std::vector<std::filesystem::path>& parts,
                   const std::filesystem::path& out) {
    if (parts.empty()) fail(out, "no parts to join");
    quiet_libav_once();
    std::vector<ConcatPart> inputs = open_parts(parts, out);
    const AVRational rate = stream_frame_rate(inputs.front().stream);

    std::filesystem::path tmp = out;
    tmp += ".tmp";
    TmpFile tmp_file(tmp);
    AVStream* stream = nullptr;
    const std::unique_ptr<AVFormatContext, OutputFree> fmt = open_joined_output(tmp, inputs.front(), stream);
    const std::vector<std::int64_t> delays = dts_delays(inputs, stream->time_base);
    const std::int64_t max_delay = std::max<std::int64_t>(0, *std::max_element(delays.begin(), delays.end()));

    const PacketPtr packet(av_packet_alloc());
    if (!packet) fail(tmp, "cannot allocate a packet", AVERROR(ENOMEM));
    JoinCursor at;
    for (std::size_t p = 0; p < inputs.size(); ++p)
        if (inputs[p].first)
            copy_part(inputs[p], fmt.get(), stream, rate, max_delay - delays[p], packet.get(), tmp, at);
    close_joined_output(fmt.get(), tmp);
    // Closed before the rename, so `out` may also be one of the parts (and Windows, which does
    // not replace open files, would manage too).
    inputs.clear();
    std::error_code ec;
    std::filesystem::rename(tmp, out, ec);
    if (ec) fail(out, "cannot rename " + tmp.string() + " into place: " + ec.message());
    tmp_file.keep = true;
}

namespace {

// The decoder of `fmt`'s best video stream, opened; the stream and its index into `stream` and
// `index`, every other stream discarded unread.
CodecPtr open_decoder(const std::filesystem::path& path, AVFormatContext* fmt, AVStream*& stream, int& index) {
    int err = avformat_find_stream_info(fmt, nullptr);
    if (err < 0) fail(path, "cannot read the stream information", err);
    const AVCodec* decoder = nullptr;
    index = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
    if (index < 0) fail(path, "no decodable video stream", index);
    stream = fmt->streams[index];
    for (unsigned k = 0; k < fmt->nb_streams; ++k)
        if (static_cast<int>(k) != index) fmt->streams[k]->discard = AVDISCARD_ALL;
    CodecPtr codec(avcodec_alloc_context3(decoder));
    if (!codec) fail(path, "cannot allocate a decoder", AVERROR(ENOMEM));
    err = avcodec_parameters_to_context(codec.get(), stream->codecpar);
    if (err < 0) fail(path, "cannot copy the stream parameters to the decoder", err);
    // Lets the decoder work out best_effort_timestamp in the stream's units.
    codec->pkt_timebase = stream->time_base;
    err = avcodec_open2(codec.get(), decoder, nullptr);
    if (err < 0) fail(path, std::string("cannot open the ") + decoder->name + " decoder", err);
    return codec;
}

// What the stream's header says: size, frame rate, codec, pixel format, time base.
DecodedVideo stream_header(const AVStream* stream) {
    DecodedVideo out;
    out.width = stream->codecpar->width;
    out.height = stream->codecpar->height;
    const AVRational rate = stream_frame_rate(stream);
    out.fps = rate.num > 0 ? av_q2d(rate) : 0.0;
    out.codec = avcodec_get_name(stream->codecpar->codec_id);
    const char* pix = av_get_pix_fmt_name(static_cast<AVPixelFormat>(stream->codecpar->format));
    out.pixel_format = pix ? pix : "";
    const char* site = av_chroma_location_name(stream->codecpar->chroma_location);
    out.chroma_location = site ? site : "";
    out.time_base = av_q2d(stream->time_base);
    return out;
}

// Decoded frames to RGBA images. The swscale context is reused across frames and rebuilt only
// if the frame format changes; swscale writes into a padded frame (see kRowAlign), and rows are
// copied out of it.
class RgbaConverter {
public:
    explicit RgbaConverter(const std::filesystem::path& path) : path_(path), rgba_(av_frame_alloc()) {
        if (!rgba_) fail(path_, "cannot allocate a frame", AVERROR(ENOMEM));
    }

    Image convert(const AVFrame* frame) {
        const auto src_fmt = static_cast<AVPixelFormat>(frame->format);
        sws_.reset(sws_getCachedContext(sws_.release(), frame->width, frame->height, src_fmt, frame->width,
                                        frame->height, AV_PIX_FMT_RGBA, kSwsFlags, nullptr, nullptr, nullptr));
        if (!sws_) fail(path_, "cannot set up the conversion to RGBA");
        // The stream's own tags when it has them; otherwise the encoder's BT.709, so our own
        // movies round-trip with the matrix they were made with.
        const int matrix_id =
            frame->colorspace == AVCOL_SPC_UNSPECIFIED ? kSwsMatrix : static_cast<int>(frame->colorspace);
        const int full_range = frame->color_range == AVCOL_RANGE_JPEG ? 1 : 0;
        const int* matrix = sws_getCoefficients(matrix_id);
        // Cheap when nothing changed: swscale only rebuilds its tables on a difference.
        sws_setColorspaceDetails(sws_.get(), matrix, full_range, matrix, 1, kBrightness, kContrast, kSaturation);
        if (rgba_->width != frame->width || rgba_->height != frame->height) {
            av_frame_unref(rgba_.get());
            rgba_->format = AV_PIX_FMT_RGBA;
            rgba_->width = frame->width;
            rgba_->height = frame->height;
            const int err = av_frame_get_buffer(rgba_.get(), kRowAlign);
            if (err < 0) fail(path_, "cannot allocate an RGBA frame", err);
        }
        const int rows = sws_scale(sws_.get(), frame->data, frame->linesize, 0, frame->height, rgba_->data,
                                   rgba_->linesize);
        if (rows != frame->height) fail(path_, "conversion to RGBA failed", rows < 0 ? rows : AVERROR_BUG);
        Image image(frame->width, frame->height);
        for (int row = 0; row < image.height; ++row)
            std::memcpy(image.pixel(0, row), rgba_->data[0] + static_cast<std::ptrdiff_t>(row) * rgba_->linesize[0],
                        static_cast<std::size_t>(4 * image.width));
        return image;
    }

private:
    const std::filesystem::path& path_;
    FramePtr rgba_;
    SwsPtr sws_;
};

// Converts every frame the decoder has ready into `out`; false once max_frames are in (a
// negative max_frames: no limit).
bool drain(AVCodecContext* codec, AVFrame* frame, RgbaConverter& rgba, int max_frames, DecodedVideo& out,
           const std::filesystem::path& path) {
    for (;;) {
        if (max_frames >= 0 && out.frames.size() >= static_cast<std::size_t>(max_frames)) return false;
        const int e = avcodec_receive_frame(codec, frame);
        if (e == AVERROR(EAGAIN) || e == AVERROR_EOF) return true;
        if (e < 0) fail(path, "cannot decode a frame", e);
        out.frames.push_back(rgba.convert(frame));
        out.pts.push_back(frame->best_effort_timestamp != AV_NOPTS_VALUE ? frame->best_effort_timestamp
                                                                         : frame->pts);
        av_frame_unref(frame);
    }
}

}  // namespace

DecodedVideo decode_video(const std::filesystem::path& path, int max_frames) {
    AVFormatContext* raw = nullptr;
    // On failure avformat_open_input frees the context itself.
    int err = avformat_open_input(&raw, path.string().c_str(), nullptr, nullptr);
    if (err < 0) fail(path, "cannot open", err);
    const std::unique_ptr<AVFormatContext, InputFree> fmt(raw);
    AVStream* stream = nullptr;
    int index = -1;
    const CodecPtr codec = open_decoder(path, fmt.get(), stream, index);
    DecodedVideo out = stream_header(stream);
    if (max_frames == 0) return out;

    const PacketPtr packet(av_packet_alloc());
    const FramePtr frame(av_frame_alloc());
    if (!packet || !frame) fail(path, "cannot allocate a frame", AVERROR(ENOMEM));
    RgbaConverter rgba(path);
    for (;;) {
        err = av_read_frame(fmt.get(), packet.get());
        if (err == AVERROR_EOF) break;
        if (err < 0) fail(path, "cannot read a packet", err);
        if (packet->stream_index != index) {
            av_packet_unref(packet.get());
            continue;
        }
        err = avcodec_send_packet(codec.get(), packet.get());
        av_packet_unref(packet.get());
        // EAGAIN cannot happen here: every frame is drained before the next packet goes in.
        if (err < 0) fail(path, "cannot decode a packet", err);
        if (!drain(codec.get(), frame.get(), rgba, max_frames, out, path)) return out;
    }
    err = avcodec_send_packet(codec.get(), nullptr);
    if (err < 0 && err != AVERROR_EOF) fail(path, "cannot flush the decoder", err);
    drain(codec.get(), frame.get(), rgba, max_frames, out, path);
    return out;
}

}  // namespace impulse::render
