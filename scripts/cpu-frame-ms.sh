#!/bin/sh
# The CPU time of one frame, for comparing builds on llvmpipe (docs/bench-results.md): the
# process's user + system seconds (every llvmpipe thread) of an N-frame render minus a
# 1-frame render (start-up, shader compilation and table builds cancel), over N - 1. On our
# shared 2-core machines the wall time of a frame moves by up to 25 % between runs of one
# binary; this moves by about 1 % within a sitting (and drifts between sittings): compare
# binaries in turn, in one sitting, never beside another job.
# usage: scripts/cpu-frame-ms.sh [-n FRAMES] [-r ROUNDS] SCENE WxH BINARY... [-- RENDER_ARGS...]
#   e.g. scripts/cpu-frame-ms.sh paper-3 640x360 /tmp/old/tyndall build/tyndall -- --mode full --no-iss
set -eu
frames=16
rounds=1
while [ $# -gt 0 ]; do
    case $1 in
    -n) frames=$2; shift 2 ;;
    -r) rounds=$2; shift 2 ;;
    *) break ;;
    esac
done
[ $# -ge 3 ] || { echo "usage: $0 [-n FRAMES] [-r ROUNDS] SCENE WxH BINARY... [-- RENDER_ARGS...]" >&2; exit 2; }
scene=$1
w=${2%x*}
h=${2#*x}
shift 2
bins=
while [ $# -gt 0 ] && [ "$1" != "--" ]; do bins="$bins $1"; shift; done
[ $# -gt 0 ] && shift
command -v /usr/bin/time > /dev/null 2>&1 || [ -x /usr/bin/time ] || { echo "$0: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
i=0
while [ $i -lt "$rounds" ]; do
    for b in $bins; do
        /usr/bin/time -o "$tmp/n" -f "%U %S" "$b" render "$scene" -o "$tmp/f_%d.pfm" --width "$w" --height "$h" \
            --frames "$frames" "$@" > /dev/null 2>&1
        /usr/bin/time -o "$tmp/1" -f "%U %S" "$b" render "$scene" -o "$tmp/one.pfm" --width "$w" --height "$h" \
            "$@" > /dev/null 2>&1
        echo "$b $(cat "$tmp/n") $(cat "$tmp/1")" |
            awk -v n="$frames" '{ printf "%s %.1f ms CPU per frame\n", $1, 1000 * (($2 + $3) - ($4 + $5)) / (n - 1) }'
    done
    i=$((i + 1))
done
