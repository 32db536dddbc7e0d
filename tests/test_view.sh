#!/bin/sh
# Claim: `tyndall view` opens a window (under Xvfb here), is driven by a script of
# frame-numbered events, and what its screenshot shows is what `tyndall render` renders
# headless for the same state: ISS off, extinction x1.25 twice, albedo +0.05, phase
# g +0.05, classic mode; the changes took effect; orbiting, moving a light and resizing
# change the picture; a resize keeps a Mie scene's phase function (the headless render at
# the new size); without a display it exits 2 naming `tyndall render`.
# usage: test_view.sh TYNDALL SOURCE_DIR OUT_DIR
set -u
bin=$1 src=$2 out=$3
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rm -rf "$out" && mkdir -p "$out"
scene="$src/tests/scenes/gl-api.json"   # extinction 0.2, albedo 0.8, Henyey-Greenstein g 0.3
"$bin" view --help > "$out/help.txt" 2>&1 || fail "view --help"
grep -q "Esc: quit" "$out/help.txt" || fail "view --help lists no controls"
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
echo "view: $fails failed"
[ "$fails" -eq 0 ]
