#!/bin/sh
# Claim: `tyndall view` opens a window (under Xvfb here), is driven by a script of
# frame-numbered events, and what its screenshot shows is what `tyndall render` renders
# headless for the same state: ISS off, extinction x1.25 twice, albedo +0.05, phase
# g +0.05, classic mode; the changes took effect; orbiting, moving a light and resizing
# change the picture; a resize keeps a Mie scene's phase function (the headless render at
# the new size); without a display it exits 2 naming `tyndall render`. The overlay and
# the help screen show in a PNG screenshot (the window as shown) and nothing else does;
# the light and exposure keys change what the state dump says they change.
# usage: test_view.sh TYNDALL SOURCE_DIR OUT_DIR
set -u
bin=$1 src=$2 out=$3
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rm -rf "$out" && mkdir -p "$out"
scene="$src/tests/scenes/gl-api.json"   # extinction 0.2, albedo 0.8, Henyey-Greenstein g 0.3
"$bin" view --help > "$out/help.txt" 2>&1 || fail "view --help"
grep -q "Esc  *quit" "$out/help.txt" || fail "view --help lists no controls"
env -u DISPLAY -u WAYLAND_DISPLAY "$bin" view "$scene" > "$out/nodisplay.txt" 2>&1
rc=$?; [ "$rc" -eq 2 ] || fail "no display: exit $rc, expected 2"
grep -q "tyndall render" "$out/nodisplay.txt" || fail "no display: the message does not name tyndall render"
printf '1 key nosuchkey\n' > "$out/bad.txt"
"$bin" view "$scene" --script "$out/bad.txt" > "$out/bad.out" 2>&1
rc=$?; [ "$rc" -eq 2 ] || fail "bad script: exit $rc, expected 2"
grep -q "bad.txt:1" "$out/bad.out" || fail "bad script: the message does not name the file and line"
printf '1 screenshot %s\n' "$out/shot.jpg" > "$out/jpg.txt"     # no JPEG writer: refused at the check
"$bin" view "$scene" --script "$out/jpg.txt" > "$out/jpg.out" 2>&1
rc=$?; [ "$rc" -eq 2 ] || fail "screenshot to .jpg: exit $rc, expected 2"
grep -q "jpg.txt:1" "$out/jpg.out" || fail "screenshot to .jpg: the message does not name the file and line"
command -v xvfb-run > /dev/null || { echo "FAIL: xvfb-run is not installed (deps/debian-packages.txt: xvfb)"; exit 1; }
cat > "$out/session.txt" <<EOS
1 screenshot $out/start.pfm
2 key i
2 key plus
2 key plus
2 key bracketright
2 key period
3 screenshot $out/fog.pfm
3 state
4 key 1
5 screenshot $out/classic.pfm
6 key 3
6 drag left 120 0
7 screenshot $out/orbit.pfm
8 key right
8 key right
8 key right
9 screenshot $out/light.pfm
10 resize 96 64
14 screenshot $out/resized.pfm
EOS
timeout 300 xvfb-run -a -s "-screen 0 1024x768x24" "$bin" view "$scene" --script "$out/session.txt" > "$out/session.out" 2>&1
rc=$?; [ "$rc" -eq 0 ] || { cat "$out/session.out"; fail "scripted session: exit $rc"; }
grep -q "state: mode full iss off extinction 0.3125 0.3125 0.3125 albedo 0.85 0.85 0.85 g 0.35" "$out/session.out" \
    || fail "the parameter changes are not in the state: $(grep state: "$out/session.out")"
"$bin" render "$scene" --no-iss --extinction 0.3125 --albedo 0.85 --phase-g 0.35 -o "$out/fog-headless.pfm" > /dev/null || fail "headless render"
"$bin" render "$scene" --mode classic -o "$out/classic-headless.pfm" > /dev/null || fail "headless classic render"
rel() { "$bin" compare "$1" "$2" 2> /dev/null | awk '/^rel_l1/ {print $2}'; }
below() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'; }
e=$(rel "$out/fog.pfm" "$out/fog-headless.pfm"); below "${e:-1}" 1e-4 || fail "viewer vs headless (edited medium): rel L1 ${e:-none}"
e=$(rel "$out/classic.pfm" "$out/classic-headless.pfm"); below "${e:-1}" 1e-4 || fail "viewer vs headless (classic): rel L1 ${e:-none}"
e=$(rel "$out/fog.pfm" "$out/start.pfm"); below 0.05 "${e:-0}" || fail "the medium edits changed too little: rel L1 ${e:-none}"
e=$(rel "$out/orbit.pfm" "$out/start.pfm"); below 0.05 "${e:-0}" || fail "orbiting changed too little: rel L1 ${e:-none}"
e=$(rel "$out/light.pfm" "$out/orbit.pfm"); below 0.01 "${e:-0}" || fail "moving the light changed too little: rel L1 ${e:-none}"
head -c 20 "$out/resized.pfm" | tr '\n' ' ' | grep -q "PF 96 64" || fail "the resized window's screenshot is not 96x64"
# a screenshot that cannot be written fails the session (it exited 0)
printf '1 screenshot %s\n' "$out/jpg.out/x.png" > "$out/unwritable.txt"
timeout 300 xvfb-run -a -s "-screen 0 1024x768x24" "$bin" view "$scene" --script "$out/unwritable.txt" > "$out/unwritable.out" 2>&1
rc=$?; [ "$rc" -eq 1 ] || fail "a screenshot that cannot be written: exit $rc, expected 1"
# a Mie phase function survives a resize (the new renderer keeps the scene's phase)
mie="$src/tests/scenes/gl-mie.json"
printf '1 resize 96 64\n5 screenshot %s\n' "$out/mie-resized.pfm" > "$out/mie.txt"
timeout 300 xvfb-run -a -s "-screen 0 1024x768x24" "$bin" view "$mie" --script "$out/mie.txt" > "$out/mie.out" 2>&1
rc=$?; [ "$rc" -eq 0 ] || { cat "$out/mie.out"; fail "Mie session: exit $rc"; }
"$bin" render "$mie" --width 96 --height 64 -o "$out/mie-headless.pfm" > /dev/null || fail "headless Mie render"
e=$(rel "$out/mie-resized.pfm" "$out/mie-headless.pfm"); below "${e:-1}" 1e-4 || fail "Mie scene after a resize vs headless: rel L1 ${e:-none}"
# the overlay (O) and the help screen (H) are drawn over the image: a PNG screenshot is the
# window as shown; at a fixed exposure two frames of one state are the same PNG, and the
# overlay and the help change it
cat > "$out/overlay.txt" <<EOS
1 screenshot $out/plain1.png
2 screenshot $out/plain2.png
3 key o
4 screenshot $out/overlay.png
5 key h
6 screenshot $out/help.png
EOS
timeout 300 xvfb-run -a -s "-screen 0 1024x768x24" "$bin" view "$scene" --exposure 2 --script "$out/overlay.txt" > "$out/overlay.out" 2>&1
rc=$?; [ "$rc" -eq 0 ] || { cat "$out/overlay.out"; fail "overlay session: exit $rc"; }
cmp -s "$out/plain1.png" "$out/plain2.png" || fail "two frames of one state are not the same PNG"
[ -s "$out/overlay.png" ] && ! cmp -s "$out/plain2.png" "$out/overlay.png" || fail "the overlay does not show in the screenshot"
[ -s "$out/help.png" ] && ! cmp -s "$out/overlay.png" "$out/help.png" || fail "the help screen does not show in the screenshot"
# the light keys on the street's first lamp (a spot: 140 110 70 W/sr, cone 18-36, at x 0):
# Y x0.8, then C (warm, the same luminance), K K (outer 40, inner 20), right (x + 0.1);
# 0 raises a fixed exposure by half a stop; on the window's sun, right turns it 5 degrees
cat > "$out/keys.txt" <<EOS
1 state
2 key y
2 key c
2 key k
2 key k
2 key right
2 key 0
3 state
EOS
timeout 300 xvfb-run -a -s "-screen 0 1024x768x24" "$bin" view street --width 96 --height 54 --exposure 2 --script "$out/keys.txt" > "$out/keys.out" 2>&1
rc=$?; [ "$rc" -eq 0 ] || { cat "$out/keys.out"; fail "keys session: exit $rc"; }
grep "state: light 0" "$out/keys.out" | tail -1 | awk '{
    lum0 = 0.2126 * 140 + 0.7152 * 110 + 0.0722 * 70; lum = 0.2126 * $13 + 0.7152 * $14 + 0.0722 * $15
    ok = $5 > 0.0999 && $5 < 0.1001 && lum > 0.8 * lum0 * 0.9999 && lum < 0.8 * lum0 * 1.0001 && $13 / $15 > 2.3 && $17 == 20 && $18 == 40
    exit !ok }' || fail "the light keys did not edit the spot as expected: $(grep 'state: light 0' "$out/keys.out" | tail -1)"
grep "state: mode" "$out/keys.out" | tail -1 | grep -q "exposure fixed 2.828" || fail "key 0 did not raise the exposure by half a stop: $(grep 'state: mode' "$out/keys.out" | tail -1)"
printf '1 state\n2 key right\n3 state\n' > "$out/sun.txt"
timeout 300 xvfb-run -a -s "-screen 0 1024x768x24" "$bin" view window --width 96 --height 54 --script "$out/sun.txt" > "$out/sun.out" 2>&1
rc=$?; [ "$rc" -eq 0 ] || { cat "$out/sun.out"; fail "sun session: exit $rc"; }
grep "state: light 0" "$out/sun.out" | awk 'NR == 1 { x = $9; y = $10; z = $11 } NR == 2 {
    hx = sqrt(x * x + z * z); hz = sqrt($9 * $9 + $11 * $11)
    ch = (x * $9 + z * $11) / (hx * hz)    # the turn about y, in the horizontal plane
    exit !($10 > y - 1e-3 && $10 < y + 1e-3 && ch > 0.99619 - 1e-4 && ch < 0.99619 + 1e-4) }' \
    || fail "the right arrow did not turn the sun 5 degrees about y: $(grep 'state: light 0' "$out/sun.out" | tr '\n' ' ')"
echo "view: $fails failed"
[ "$fails" -eq 0 ]
