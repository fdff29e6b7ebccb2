#!/bin/sh
# movie.sh FRAMES_DIR OUT.mp4 [STRIP.png] - a run's display as a movie,
# from what `rcsim run --frames-dir` wrote: each frame beside its
# reference image (the full ray-traced picture of that moment), the PSNR
# curve under them with the frame's time marked, one frame per recorded
# frame at its virtual time (frames.tsv's interval), H.264 in an MP4
# (ffmpeg) that a browser plays. STRIP.png, if given, gets five frames
# side by side, spread over the run. The output appears whole or not at
# all: it is written beside OUT and moved into place.
set -eu
dir=$1
out=$2
strip=${3:-}
table="$dir/frames.tsv"
if [ ! -f "$table" ]; then echo "movie: no $table (rcsim run --frames-dir writes it)" >&2; exit 2; fi
set -- $(sed -n 's/^# width \([0-9]*\) height \([0-9]*\) interval \([0-9.e+-]*\)$/\1 \2 \3/p' "$table")
if [ $# -ne 3 ]; then echo "movie: $table: no size line" >&2; exit 2; fi
w=$1 h=$2 interval=$3
n=$(grep -vc '^#' "$table")
if [ "$n" -lt 1 ]; then echo "movie: $table: no frames" >&2; exit 2; fi
# side by side, scaled up (nearest pixel) to at least 640 wide, so that
# the curve's labels fit; every dimension even, as H.264 wants
zoom=$(( (640 + 2 * w - 1) / (2 * w) ))
mw=$(( 2 * w * zoom ))
ch=$(( mw / 4 < 160 ? 160 : mw / 4 ))
gnuplot -e "dir='$dir'; n=$n; w=$mw; h=$ch" plots/movie_curve.gp
fps=$(awk -v i="$interval" 'BEGIN { printf "%.6f", 1 / i }')
tmp="$out.part.mp4"
ptmp="${strip:-$out}.part.png"
trap 'rm -f "$tmp" "$ptmp"' EXIT
ffmpeg -nostdin -y -loglevel error \
    -framerate "$fps" -pattern_type glob -i "$dir/frame_*.png" \
    -framerate "$fps" -pattern_type glob -i "$dir/ref_*.png" \
    -framerate "$fps" -pattern_type glob -i "$dir/curve_*.png" \
    -filter_complex "[0:v][1:v]hstack=inputs=2,scale=iw*$zoom:ih*$zoom:flags=neighbor[top];[top][2:v]vstack=inputs=2,pad=ceil(iw/2)*2:ceil(ih/2)*2,format=yuv420p[v]" \
    -map "[v]" -c:v libx264 -r "$fps" -movflags +faststart "$tmp"
mv "$tmp" "$out"
echo "movie: $out ($n frames at $fps a second)"
if [ -n "$strip" ]; then
    # frames 1, 1 + (n-2)/4, ..., n-1, rounded: the run from its first
    # shown frame to its last (frame 0, at time 0, has nothing traced yet)
    pick=$(awk -v n="$n" 'BEGIN { f = n > 1 ? 1 : 0; for (k = 0; k < 5; k++) printf "%seq(n\\,%d)", k ? "+" : "", int(f + k * (n - 1 - f) / 4 + 0.5) }')
    sz=$(( zoom > 1 ? zoom / 2 : 1 ))
    ffmpeg -nostdin -y -loglevel error -pattern_type glob -i "$dir/frame_*.png" \
        -vf "select='$pick',scale=iw*$sz:ih*$sz:flags=neighbor,tile=5x1:padding=4:color=white" \
        -frames:v 1 -update 1 -f image2 "$ptmp"
    mv "$ptmp" "$strip"
    echo "movie: $strip"
fi
