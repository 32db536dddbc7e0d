#!/bin/sh
# How much the volumetric shadows show in Figure 1: the scatter and full panels of
# `tyndall render SCENE --mode all` compared as displayed (exposure 3, 8-bit sRGB).
# usage: fig1-contrast.sh TYNDALL [SCENE] [WIDTH HEIGHT] [OUT_DIR]
# prints display_mean_abs (the mean |scatter - full| per pixel and channel, as a
# fraction of 255) and display_over_2pct (the share of pixels differing by > 2 %)
set -eu
bin=$1 scene=${2:-fig1} w=${3:-640} h=${4:-360} out=${5:-out/fig1-contrast}
"$bin" render "$scene" --mode scatter --width "$w" --height "$h" -o "$out/scatter.pfm" > /dev/null
"$bin" render "$scene" --mode full --width "$w" --height "$h" -o "$out/full.pfm" > /dev/null
"$bin" compare "$out/full.pfm" "$out/scatter.pfm" --exposure 3 | grep display_
