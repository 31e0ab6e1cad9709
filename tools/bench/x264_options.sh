#!/usr/bin/env bash
# x264 options for the default movie, weighed one at a time (each on top of b-adapt=0): ffmpeg's
# libx264 (the library the movie is made with) encodes the PNG frames of a default run, already
# converted to yuv420p (BT.709), at superfast, crf 25, a key frame every 60 frames and 2 threads,
# as VideoEncoder does; per setting the CPU time of the whole ffmpeg process a frame (median of
# ROUNDS interleaved rounds; reading the raw frames is the same for every setting), the bitrate at
# 30 frames/s and PSNR and SSIM against the frames.
#   tools/bench/x264_options.sh [FRAMES_DIR]   (default: a 3e5-collision default run's 225 frames,
#                                               made with build/tools/impulse or $IMPULSE)
#   ROUNDS=3 (default)
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${ROUNDS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
frames=${1:-}
if [ -z "$frames" ]; then
    "${IMPULSE:-build/tools/impulse}" run -q --out "$work/run" --events 3e5 --set output.frames=true \
        --set output.movie=false >/dev/null 2>&1
    frames=$work/run/frames
fi
first=$(ls "$frames" | head -1)
size=$(ffprobe -v error -select_streams v:0 -show_entries stream=width,height -of csv=p=0:s=x "$frames/$first")
n=$(ls "$frames"/frame_*.png | wc -l)
start=${first#frame_}; start=${start%.png}
ffmpeg -v error -y -framerate 30 -start_number "$((10#$start))" -i "$frames/frame_%06d.png" \
    -vf scale=out_color_matrix=bt709:out_range=tv -pix_fmt yuv420p -f rawvideo "$work/f.yuv"
input=(-f rawvideo -pix_fmt yuv420p -s "$size" -framerate 30 -i "$work/f.yuv")

# name|x264-params|extra ffmpeg options
settings=(
    "default: b-adapt=0, no-8x8dct, scenecut=0|b-adapt=0:no-8x8dct=1:scenecut=0|"
    "b-adapt=0 alone|b-adapt=0|"
    "superfast as it is (adaptive B-frames; the previous default)||"
    "bframes=0|bframes=0|"
    "bframes=0, crf 27|bframes=0|-crf 27"
    "cabac=0|b-adapt=0:cabac=0|"
    "no-8x8dct|b-adapt=0:no-8x8dct=1|"
    "weightp=0|b-adapt=0:weightp=0|"
    "scenecut=0|b-adapt=0:scenecut=0|"
    "partitions=none|b-adapt=0:partitions=none|"
    "no-mbtree|b-adapt=0:no-mbtree=1|"
    "rc-lookahead=0, sync-lookahead=0|b-adapt=0:rc-lookahead=0:sync-lookahead=0|"
    "sliced-threads|b-adapt=0:sliced-threads=1|"
    "1 thread|b-adapt=0|-threads 1"
    "aq-mode=0|b-adapt=0:aq-mode=0|"
    "subme=0|b-adapt=0:subme=0|"
)

encode() {  # params extra out -> CPU seconds (user + system) on stdout
    local params=$1 extra=$2 out=$3 TIMEFORMAT='%U %S'
    # shellcheck disable=SC2086
    { time ffmpeg -v error -y -threads 1 "${input[@]}" -c:v libx264 -preset superfast -crf 25 -g 60 \
        -threads 2 $extra ${params:+-x264-params "$params"} "$out" ; } 2>&1 | awk '{print $1 + $2}'
}

declare -A cpu
for ((r = 0; r < rounds; r++)); do
    for k in "${!settings[@]}"; do
        IFS='|' read -r _ params extra <<<"${settings[$k]}"
        cpu[$k]="${cpu[$k]:-} $(encode "$params" "$extra" "$work/$k.mp4")"
    done
done

echo "x264 superfast, crf 25, $n frames of $size, median of $rounds rounds (load: $(cut -d' ' -f1-3 /proc/loadavg))"
echo
echo "| setting | CPU ms/frame | Mbit/s at 30 fps | PSNR dB | SSIM |"
echo "|---|---|---|---|---|"
for k in "${!settings[@]}"; do
    IFS='|' read -r name _ _ <<<"${settings[$k]}"
    # shellcheck disable=SC2086
    ms=$(printf '%s\n' ${cpu[$k]} | sort -g | awk -v n="$n" '{a[NR] = $1} END {print 1000 * a[int((NR + 1) / 2)] / n}')
    bytes=$(stat -c %s "$work/$k.mp4")
    quality=$(ffmpeg -v info -i "$work/$k.mp4" "${input[@]}" -lavfi "[0:v]split[a][b];[1:v]split[c][d];[a][c]psnr;[b][d]ssim" -f null - 2>&1 |
        awk '/PSNR/ {for (i = 1; i <= NF; ++i) if ($i ~ /^average:/) p = substr($i, 9)}
             /SSIM/ {for (i = 1; i <= NF; ++i) if ($i ~ /^All:/) s = substr($i, 5)}
             END {printf "%.2f | %.4f", p, s}')
    printf '| %s | %.2f | %.2f | %s |\n' "$name" "$ms" "$(awk -v b="$bytes" -v n="$n" 'BEGIN {print b * 8 * 30 / n / 1e6}')" "$quality"
done
