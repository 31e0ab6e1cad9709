// H.264 MP4 movies through libavcodec/libavformat/libswscale: yuv420p (what browsers play),
// constant frame rate, one frame per snapshot, timestamps frame k -> k / fps.
// Written to "<path>.tmp" (muxer chosen explicitly: "mp4") and renamed by finish(), so a final
// name never holds a half-written movie; an encoder destroyed without finish() removes its
// temporary file.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "image.h"

namespace impulse::render {

struct VideoOptions {
    int fps = 30;
    // libx264 settings (the scene's output.video_preset and output.video_crf; these defaults are
    // the scene's, and a render test checks that they agree). Measured with ffmpeg's libx264 and
    // its psnr filter on the 440 frames of a 1e6-collision default run when the default was
    // chosen (494x1280, 30 frames/s; CPU time of the encoder alone, 2 threads; the comparison of
    // today's default, with PSNR, is tools/bench/x264_options.sh):
    // superfast at crf 25 makes 3.8 Mbit/s at 7.3-7.6 ms a frame, PSNR 36.2 dB; veryfast with
    // x264's "animation" tune at crf 23, the previous default, 3.8 Mbit/s at 16-17 ms, 38.4 dB;
    // superfast with the tune at crf 26 3.7 Mbit/s at 8.1-8.3 ms, 35.9 dB; ultrafast at crf 23
    // 11 Mbit/s at 3.7-4 ms, 40.2 dB, with faint ghost outlines of moved disks on the white
    // (it turns deblocking, CABAC, B-frames and sub-pixel motion off). So the default is
    // superfast, crf 25, no tune: the encoder's cost halved for the same bitrate, and no blocks
    // in the sparse gas at the top (frames viewed at 2x: at most a faint smudge on the white).
    const char* preset = "superfast";
    const char* tune = "";  // empty or null: none ("animation", "stillimage", ...)
    int crf = 25;
    // Extra libx264 options ("key=value:key=value", x264's own syntax; empty or null: none).
    // FFmpeg 5.1 only warns (on stderr) about a key x264 does not know, and goes on without it.
    // The default, measured by tools/bench/x264_options.sh (ffmpeg's libx264 on the 225 frames of
    // a 3e5-collision default run, crf 25, 2 threads, interleaved rounds; README's Performance):
    // b-adapt=0 places superfast's B-frames at fixed positions instead of weighing each in the
    // lookahead, no-8x8dct drops the 8x8 transform (nothing to gain on these flat frames) and
    // scenecut=0 the scene-cut test (a simulation has none; key frames stay every 2 s): 8.2 CPU
    // ms a frame against 9.4 for superfast as it is, 3.78 Mbit/s against 3.80, PSNR 36.41 dB
    // against 36.37, disk outlines as crisp; in bench render's pipeline 11.0 against 12.4 ms.
    // Turning B-frames off instead saves about as much but makes 4.75 Mbit/s at crf 25, and at
    // crf 27 (3.70 Mbit/s) 35.5 dB with visibly softer outlines; cabac=0 4.1 Mbit/s.
    const char* x264_params = "b-adapt=0:no-8x8dct=1:scenecut=0";
    // Two: measured 152 frames/s for the whole pipeline against 126 with one (bench render, when
    // the default frame was 720x1280); the engine mostly waits on the snapshot queue meanwhile,
    // so the cores are free.
    int threads = 2;
};

class VideoEncoder {
public:
    // Width and height must be even (yuv420p). Throws RenderError (no libx264, cannot open...).
    VideoEncoder(const std::filesystem::path& path, int width, int height, const VideoOptions& = {});
    ~VideoEncoder();
    VideoEncoder(const VideoEncoder&) = delete;
    VideoEncoder& operator=(const VideoEncoder&) = delete;

    // One RGBA frame of the encoder's size (row 0 at the top).
    void add(const Image& frame);
    // One frame already in yuv420p: a Y plane of width x height, U and V of (width/2) x
    // (height/2); strides in bytes (0: tight rows).
    void add_yuv(const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, int y_stride = 0,
                 int uv_stride = 0);
    // Flushes the encoder, writes the trailer, renames into place. Throws RenderError.
    void finish();
    std::int64_t frames() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The encoder's colour conversion: RGBA (alpha ignored) to yuv420p, BT.709 in limited range,
// each chroma sample the average of its 2x2 block. Width and height must be even; strides in
// bytes. Its own code rather than swscale's: faster than swscale's bilinear path when it was
// written (which also needed a padded copy for narrow widths), with the same values within one
// step; its cost a frame is `impulse bench render`'s "render + yuv420p conversion" row less its
// "render only" row. Throws RenderError for odd sizes or short strides.
void rgba_to_yuv420(const Image& image, std::uint8_t* y, int y_stride, std::uint8_t* u, std::uint8_t* v,
                    int uv_stride);

// Joins MP4 movies made by VideoEncoder with the same size and frame rate into one, without
// re-encoding (stream copy; each part starts with a key frame), timestamps continuing from one
// part to the next. Written to "<out>.tmp" and renamed. Throws RenderError naming the part that
// does not fit. Used when a run resumed from a checkpoint has its movie in several parts.
void concat_movies(const std::vector<std::filesystem::path>& parts, const std::filesystem::path& out);

// Reads a movie back (for the tests and `impulse diff` on movies): every frame decoded as RGBA.
struct DecodedVideo {
    int width = 0, height = 0;
    double fps = 0;
    std::string codec, pixel_format;
    std::string chroma_location;  // where the stream says chroma samples sit ("center", "left", ...)
    std::vector<Image> frames;
    std::vector<std::int64_t> pts;  // in stream time_base units
    double time_base = 0;           // seconds per pts unit
};
// Throws RenderError. max_frames < 0: all.
DecodedVideo decode_video(const std::filesystem::path& path, int max_frames = -1);

}  // namespace impulse::render
