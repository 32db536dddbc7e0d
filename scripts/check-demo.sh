#!/bin/sh
# The files `make demo` promises in the README, each there and not empty, and the
# animation a real video: usage: check-demo.sh OUT_DIR (default out)
set -u
out=${1:-out}
fails=0
need() { if [ -s "$1" ]; then :; else echo "check-demo: $1 is missing or empty"; fails=$((fails + 1)); fi; }
need "$out/fig1.png"
need "$out/street.png"
need "$out/window.png"
i=0
while [ $i -lt 24 ]; do need "$(printf '%s/anim/frame%04d.png' "$out" $i)"; i=$((i + 1)); done
need "$out/anim.mp4"
need "$out/tables/gamma.png"
need "$out/tables/surface.png"
if command -v ffprobe > /dev/null 2>&1 && [ -s "$out/anim.mp4" ]; then
    n=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$out/anim.mp4")
    [ "$n" = 24 ] || { echo "check-demo: $out/anim.mp4 has ${n:-no} frames, expected 24"; fails=$((fails + 1)); }
fi
[ $fails -eq 0 ] && echo "check-demo: every file the README promises is in $out/"
[ $fails -eq 0 ]
