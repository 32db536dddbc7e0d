#!/bin/sh
# One short bench on a GPU (issues 12, 27): paper-1..3 and the 16-lamp street at 1280x720
# and 1920x1080, the paper's Table I (classic, full-no-iss, full), each light's reach
# (full-no-iss+reach), the ISS that sees the walls (full+occluded, issue 28: its cost on a
# GPU; its error only means something against an occluded reference, which this run does
# not make), the volumetric shadows from cube maps (full-no-iss+map, 1024
# texels per side: docs/shadow-map-volumes.md, a method for a GPU), the methods engines
# ship (raymarch-64, froxel-160x90x64, and as engines configure them: raymarch-half,
# froxel-engine), the paper's method with its medium at a quarter of the resolution in each
# direction and its untrusted pixels drawn again (full-no-iss/4+refine, and /2+refine:
# docs/downsampled-medium.md), and the
# effect over an engine's frame at half resolution (classic+effect/2), headless through
# EGL (the NVIDIA driver's EGL device when EGL_PLATFORM_SURFACELESS_MESA is not there),
# 10 frames after 3 of warm-up. Then window at 1280x720 (classic, full-no-iss, full): its
# moving lamp's ISS grid in the room's medium built each frame by a compute pass on a GPU,
# by the CPU on llvmpipe (docs/lights.md).
# References: no-ISS, from the CPU reference renderer on every core, each on a sample of
# 230 400 pixels (the default --reference-pixels: one pixel per 2 x 2 or 3 x 3 block and
# every pixel of the bright blocks, docs/bench.md; on 2 cores such a sample takes 3.5 s
# for paper-1 and 20 s for the 16-lamp street, up to twice that with the bright blocks);
# the whole run is meant to stay under 10 minutes.
# usage: scripts/gpu-bench.sh [OUT_DIR]   (needs build/tyndall: `make build` first, or a
# build folder carried over from a machine with the same Debian packages)
set -eu
out=${1:-out/gpu-bench}
bin=build/tyndall
[ -x "$bin" ] || { echo "gpu-bench: $bin is missing: run make build (or carry build/)" >&2; exit 2; }
command -v nvidia-smi > /dev/null 2>&1 && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
mkdir -p "$out"
"$bin" bench --scenes paper-1,paper-2,paper-3,street-16 --sizes 1280x720,1920x1080 \
    --methods classic,full-no-iss,full,full-no-iss+reach,full+occluded,full-no-iss+map,full-no-iss/2+refine,full-no-iss/4+refine,raymarch-64,raymarch-half,froxel-160x90x64,froxel-engine,classic+effect/2 \
    --frames 10 --warmup 3 --reference no-iss --threads "$(nproc)" --no-plot --out "$out" --cache "$out/cache"
cat "$out/bench.md"
"$bin" bench --scenes window --sizes 1280x720 --methods classic,full-no-iss,full \
    --frames 10 --warmup 3 --reference no-iss --threads "$(nproc)" --no-plot --out "$out/window" --cache "$out/cache"
cat "$out/window/bench.md"
