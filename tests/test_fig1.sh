#!/bin/sh
# Claim: Figure 1 shows the volumetric shadows: its scatter and full panels, as displayed
# (exposure 3, 8-bit sRGB), differ by a mean of at least 4.4 % of the 8-bit range per
# pixel and channel: 5x the 0.87 % of the fig1 scene before issue 14 (whose pillars'
# shadows ran away from the eye). At 320x180 (the figure is 640x360; the mean moves by
# less than 1e-3 between the two sizes).
# usage: test_fig1.sh TYNDALL SOURCE_DIR OUT_DIR
set -u
bin=$1 src=$2 out=$3
rm -rf "$out" && mkdir -p "$out"
sh "$src/scripts/fig1-contrast.sh" "$bin" fig1 320 180 "$out" > "$out/contrast.txt" || { echo "FAIL: fig1-contrast.sh"; exit 1; }
cat "$out/contrast.txt"
m=$(awk '/^display_mean_abs/ {print $2}' "$out/contrast.txt")
awk -v m="${m:-0}" 'BEGIN { exit !(m + 0 >= 0.044) }' || { echo "FAIL: scatter vs full mean difference ${m:-none} < 0.044"; exit 1; }
echo "fig1: scatter vs full differ by $m of the 8-bit range (>= 0.044)"
