#!/bin/sh
# Claim: `tyndall bench --quick` (the CI smoke test) completes and its numbers are sane:
# one result per scene and method, every time finite and positive with min <= median <=
# max, every error finite; the paper's method without ISS within 1% relative L1 of the
# no-ISS reference; classic (no medium) far from it; ray marching closer with 128 steps
# than with 16; the downsampled effects carry their error against the full-resolution
# one, the +reach methods their cutoff, the cube maps' shadows within 2 %, froxel-engine its ghosting; the markdown, the crops
# and the plots are written; a second run reuses the cached reference; a reference of a
# sample of the pixels (--reference-pixels) gives the whole image's errors within 25 % where
# they are spread (classic, froxels; the paper's method's few pixels' error stays < 1 %);
# bad options exit 2 naming what was wrong. Never a speed.
# usage: test_bench.sh TYNDALL OUT_DIR
set -u
bin=$1 out=$2
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rm -rf "$out" && mkdir -p "$out"
command -v jq > /dev/null || { echo "FAIL: jq is not installed (deps/debian-packages.txt)"; exit 1; }
"$bin" bench --quick --out "$out/run" --cache "$out/cache" > "$out/quick.txt" 2> "$out/quick.err"
rc=$?; [ "$rc" -eq 0 ] || { cat "$out/quick.err"; fail "bench --quick: exit $rc"; }
j="$out/run/bench.json"
[ -s "$j" ] || { echo "FAIL: no $j"; exit 1; }
check() { # a jq expression that must be true
    jq -e "$1" "$j" > /dev/null || fail "$2"
}
check '.results | length == 72' "expected 3 scenes x 24 methods"
check '[.results[] | .frame_ms_median > 0 and .frame_ms_min > 0 and .frame_ms_min <= .frame_ms_median
        and .frame_ms_median <= .frame_ms_max and .frames >= 1] | all' "a frame time is missing, not positive or out of order"
check '[.results[] | (.rel_l1 | type) == "number" and .rel_l1 >= 0 and (.p99_rel_error | type) == "number"
        and .non_finite == 0] | all' "an error is missing or not finite, or an image has NaN/Inf"
check '[.results[] | (.device | length) > 0 and .width == 160 and .height == 90] | all' "device or size missing"
check '[.results[] | select(.method == "full-no-iss") | .rel_l1 < 0.01] | all' "full-no-iss over 1% of the reference"
# the effect over an engine's classic frame: the fog is there (classic alone is > 0.5 off),
# though the engine's own lights are not dimmed by the fog on their way to its surfaces
check '[.results[] | select(.method == "classic+effect") | .rel_l1 < 0.3] | all' \
    "classic+effect (composite_view over an engine frame) does not add the fog"
# the downsampled effects are measured against the full-resolution one: finite, and not
# another image (the quick bench's 160x90 is 40x23 at /4: a coarse upsampling)
check '[.results[] | select(.method == "classic+effect/2" or .method == "classic+effect/4")
        | (.vs_twin_rel_l1 | type == "number") and .vs_twin_rel_l1 > 0 and .vs_twin_rel_l1 < 0.2] | all' \
    "classic+effect/2 or /4: its error against classic+effect is missing, zero or over 0.2"
# the paper's method with its medium downsampled: measured against its twin at every
# pixel, and near the reference (the surfaces exact, the medium upsampled)
check '[.results[] | select(.method == "full-no-iss/2" or .method == "full-no-iss/4" or .method == "full/2")
        | (.vs_twin_rel_l1 | type == "number") and .vs_twin_rel_l1 > 0 and .vs_twin_rel_l1 < 0.2] | all' \
    "full-no-iss/2, /4 or full/2: its error against its twin is missing, zero or over 0.2"
check '[.results[] | select(.method == "full-no-iss/2") | .rel_l1 < 0.1] | all' \
    "full-no-iss/2 over 10% of the reference"
# refined, closer to its twin than without (the same scene)
for s in paper-1 paper-2 paper-3; do
    jq -e --arg s "$s" '[.results[] | select(.scene == $s)] as $r
        | ($r[] | select(.method == "full-no-iss/2+refine") | .vs_twin_rel_l1)
          < ($r[] | select(.method == "full-no-iss/2") | .vs_twin_rel_l1)' "$j" > /dev/null \
        || fail "$s: full-no-iss/2+refine no closer to full-no-iss than full-no-iss/2"
done
# each light's reach: the cutoff recorded (1 % of the reference's mean radiance), and the
# image within 1 % of the reference as full-no-iss is
check '[.results[] | select(.method == "full-no-iss+reach") | .radiance_cutoff > 0 and .rel_l1 < 0.01] | all' \
    "full-no-iss+reach: no cutoff recorded, or over 1% of the reference"
# the cube maps' volumetric shadows: a texel's staircase at their edges
check '[.results[] | select(.method == "full-no-iss+map") | .rel_l1 < 0.02] | all' \
    "full-no-iss+map (the cube maps' shadows, 512 texels) over 2% of the reference"
# the method with history carries its ghosting: a moving frame against the still frames
check '[.results[] | select(.method == "froxel-engine") | (.moving_vs_still_rel_l1 | type == "number")
        and .moving_vs_still_rel_l1 >= 0] | all' "froxel-engine: no moving-frame error recorded"
check '[.results[] | select(.method == "classic") | .rel_l1 > 0.5] | all' "classic (no medium) looks like the fog"
check '[.results[] | select(.method | startswith("raymarch") or startswith("froxel")) | .rel_l1 < 0.3] | all' \
      "a baseline is over 30% off the reference"
for s in paper-1 paper-2 paper-3; do
    jq -e --arg s "$s" '[.results[] | select(.scene == $s)] as $r
        | ($r[] | select(.method == "raymarch-128") | .rel_l1) < ($r[] | select(.method == "raymarch-16") | .rel_l1)' \
        "$j" > /dev/null || fail "$s: 128 ray-marching steps no closer than 16"
    [ -s "$out/run/crops-$s-160x90.png" ] || fail "no crops for $s"
    [ -s "$out/run/plot-$s.png" ] || fail "no plot for $s"
done
grep -q '| paper-2 | 160x90 |' "$out/run/bench.md" || fail "bench.md has no Table I row"
"$bin" bench --quick --scenes paper-1 --methods classic --out "$out/again" --cache "$out/cache" --no-plot \
    > /dev/null 2> "$out/again.err" || fail "second run"
grep -q "reference paper-1 160x90 (no-iss): $out/cache/" "$out/again.err" || fail "the cached reference was not reused"
# the reference on a sample: one pixel per 4 x 4 block (at most 1600 blocks of 160x90),
# every pixel of the bright ones; the same methods' errors as against the whole reference
"$bin" bench --quick --scenes paper-1,paper-2 --methods classic,full-no-iss,froxel-160x90x64 --reference-pixels 1600 \
    --out "$out/sampled" --cache "$out/cache" --no-plot > /dev/null 2> "$out/sampled.err" || fail "the sampled run"
js="$out/sampled/bench.json"
jq -e '[.results[] | .reference_block == 4 and .reference_share > 1 / 16 and .reference_share < 0.5] | all' "$js" \
    > /dev/null || fail "the sampled run: expected one pixel per 4 x 4 block and some bright blocks whole"
jq -e -s '[.[1].results[] as $s | .[0].results[] | select(.scene == $s.scene and .method == $s.method
        and .method != "full-no-iss") | ((($s.rel_l1 - .rel_l1) | fabs) < 0.25 * .rel_l1)] | length == 4 and all' \
    "$j" "$js" > /dev/null || fail "a sampled reference's rel L1 more than 25 % from the whole image's"
jq -e '[.results[] | select(.method == "full-no-iss") | .rel_l1 < 0.01] | length == 2 and all' "$js" > /dev/null ||
    fail "full-no-iss over 1 % of a sampled reference"
ls "$out/cache" | grep -q -- '-160x90-1in16-no-iss-' || fail "the sampled reference was not cached as such"
expect2() { # args: what-to-find, bench arguments...
    what=$1; shift
    "$bin" bench "$@" --out "$out/bad" > /dev/null 2> "$out/bad.err"
    rc=$?; [ "$rc" -eq 2 ] || fail "bench $*: exit $rc, expected 2"
    grep -q -- "$what" "$out/bad.err" || fail "bench $*: the message does not name '$what'"
}
expect2 "--sizes" --sizes 0x5
expect2 "nope" --methods full,nope
expect2 "nosuch.json" --scenes "$out/nosuch.json"
expect2 "--reference" --reference exact
expect2 "--frames" --frames 0
expect2 "--reference-pixels" --reference-pixels -1
[ "$fails" -eq 0 ] && echo "bench: all checks passed"
exit "$fails"
