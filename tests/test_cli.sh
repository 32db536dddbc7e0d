#!/bin/sh
# The command line: help, version, errors with status 2, and the tables demo.
set -u
bin=$1
out=$2
fails=0
passes=0
check() { # name, expected status, command...
    name=$1; want=$2; shift 2
    "$@" >"$out/stdout" 2>"$out/stderr"
    got=$?
    if [ "$got" -ne "$want" ]; then
        echo "FAIL: $name: exit $got, expected $want"; cat "$out/stderr"; fails=$((fails + 1))
    else
        passes=$((passes + 1))
    fi
}
expect_text() { # name, file, text
    if grep -q -- "$3" "$2"; then passes=$((passes + 1)); else echo "FAIL: $1: '$3' not in $2:"; cat "$2"; fails=$((fails + 1)); fi
}
expect_no_text() { # name, file, text
    if grep -q -- "$3" "$2"; then echo "FAIL: $1: '$3' in $2:"; cat "$2"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
}
mkdir -p "$out"
check "help" 0 "$bin" --help
expect_text "help lists tables" "$out/stdout" "tables"
check "version" 0 "$bin" --version
expect_text "version" "$out/stdout" "tyndall 0.1.0"
check "no command" 2 "$bin"
check "unknown command" 2 "$bin" frobnicate
expect_text "unknown command named" "$out/stderr" "unknown command 'frobnicate'"
check "tables help" 0 "$bin" tables --help
expect_text "tables help" "$out/stdout" "usage: tyndall tables"
check "tables bad g" 2 "$bin" tables --g 1.5 -o "$out/t"
expect_text "bad g named" "$out/stderr" "phase.g"
check "tables g not a number" 2 "$bin" tables --g abc
expect_text "g not a number" "$out/stderr" "--g: expected a finite number"
check "tables unknown phase" 2 "$bin" tables --phase fuzzy
expect_text "unknown phase" "$out/stderr" "fuzzy"
check "tables unknown option" 2 "$bin" tables --bogus
check "tables run" 0 "$bin" tables -o "$out/t" --rays 2000 --surface-points 2
expect_text "tables size" "$out/stdout" "gamma tables"
expect_text "tables error" "$out/stdout" "L_dss error"
for f in gamma.png surface.png; do
    if [ -s "$out/t/$f" ]; then passes=$((passes + 1)); else echo "FAIL: $out/t/$f missing"; fails=$((fails + 1)); fi
done
# info: a built-in scene, a scene file, a mesh file, and a bad scene (status 2, file and field named)
src=$(cd "$(dirname "$0")/.." && pwd)
check "info fig1" 0 "$bin" info fig1
expect_text "info counts triangles" "$out/stdout" "objects    19, 3976 triangles"
expect_no_text "info: an unbounded medium is not also clear air" "$out/stdout" "clear air"
check "info paper-3" 0 "$bin" info paper-3
expect_text "paper-3 triangles" "$out/stdout" "136266 triangles"
check "info file" 0 "$bin" info "$src/tests/scenes/all-features.json"
expect_text "info names objects" "$out/stdout" "tetra"
check "info gltf" 0 "$bin" info "$src/tests/scenes/data/light.gltf"
expect_text "info lists the KHR light" "$out/stdout" "bulb"
# lights named after long node names keep the table's columns: every type word starts in one column
check "info long light names" 0 "$bin" info "$src/tests/scenes/long-light-names.json"
cols=$(grep -E ' (point|spot|directional) ' "$out/stdout" | awk '{ match($0, / (point|spot|directional) /); print RSTART }' | sort -u | wc -l)
if [ "$cols" -eq 1 ]; then passes=$((passes + 1)); else echo "FAIL: info light columns: type words in $cols columns:"; cat "$out/stdout"; fails=$((fails + 1)); fi
check "info bad scene" 2 "$bin" info "$src/tests/scenes-bad/sphere-radius-negative.json"
expect_text "bad scene message" "$out/stderr" "sphere-radius-negative.json: objects\[0\].radius: expected a number > 0, got -1"
check "info missing file" 2 "$bin" info /nonexistent/scene.json
expect_text "missing file named" "$out/stderr" "/nonexistent/scene.json: cannot open"
check "info unknown scene" 2 "$bin" info not-a-scene
check "info help" 0 "$bin" info --help
expect_text "info help lists built-ins" "$out/stdout" "paper-1"

# compare: two 2x1 PFM images written here (perl is part of every Debian system)
perl -e 'print "PF\n2 1\n-1.0\n", pack("f<*", 1, 1, 1, 2, 2, 2)' > "$out/b.pfm"
perl -e 'print "PF\n2 1\n-1.0\n", pack("f<*", 1, 1, 1, 2, 2, 2.6)' > "$out/a.pfm"
check "compare" 0 "$bin" compare "$out/a.pfm" "$out/b.pfm" --error-map "$out/map.png"
expect_text "compare rel_l1" "$out/stdout" "rel_l1     0.0666667"
expect_text "compare over 5%" "$out/stdout" "over_5pct  0.5"
if [ -s "$out/map.png" ]; then passes=$((passes + 1)); else echo "FAIL: error map missing"; fails=$((fails + 1)); fi
check "compare size mismatch" 2 "$bin" compare "$out/a.pfm" "$out/t/gamma.png"
check "compare one file" 2 "$bin" compare "$out/a.pfm"

# reference: a tiny render, its files, and refusals
check "reference tiny" 0 "$bin" reference "$src/tests/scenes/ref-overlap.json" --no-iss --width 8 --height 6 -o "$out/ref.pfm"
expect_text "reference reports" "$out/stdout" "shadow rays"
check "reference compares to itself" 0 "$bin" compare "$out/ref.pfm" "$out/ref.pfm"
expect_text "identical images" "$out/stdout" "rel_l1     0"
check "reference png" 0 "$bin" reference fig1 --iss-unoccluded --width 8 --height 5 -o "$out/ref.png" --threads 1
if [ -s "$out/ref.png" ]; then passes=$((passes + 1)); else echo "FAIL: ref.png missing"; fails=$((fails + 1)); fi
check "reference default iss (occluded)" 0 "$bin" reference "$src/tests/scenes/ref-iss-occluded.json" --width 4 --height 3 -o "$out/occ.pfm" --iss-directions 160
expect_text "reference counts secondary rays" "$out/stdout" "ISS secondary rays"
check "reference bad iss-directions" 2 "$bin" reference fig1 --iss-directions 10 -o "$out/x.pfm"
check "reference no output" 2 "$bin" reference fig1
check "reference bad spp" 2 "$bin" reference fig1 --spp 0 -o "$out/x.pfm"
expect_text "spp range" "$out/stderr" "--spp: expected an integer in \[1, 64\], got '0'"
check "reference bad scene" 2 "$bin" reference "$src/tests/scenes-bad/camera-fov-zero.json" --no-iss -o "$out/x.pfm"
expect_text "reference names the field" "$out/stderr" "camera.fov_y"
# a spot light beside a point light: every command renders it, ISS included, without a word
check "render spot" 0 "$bin" render "$src/tests/scenes/spot-and-point.json" -o "$out/spot.pfm"
if grep -q "warning" "$out/stderr"; then echo "FAIL: render spot: warned"; cat "$out/stderr"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
check "reference spot" 0 "$bin" reference "$src/tests/scenes/spot-and-point.json" --no-iss -o "$out/spot-ref.pfm"
if grep -q "warning" "$out/stderr"; then echo "FAIL: reference spot: warned"; cat "$out/stderr"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
# a directional light: rendered without a word by the paper's method and the baselines;
# in a medium that ends every light's ISS renders, a light outside the box's too
check "render directional" 0 "$bin" render "$src/tests/scenes/sun-clear-air.json" -o "$out/dir.pfm"
if grep -q "warning" "$out/stderr"; then echo "FAIL: render directional: warned"; cat "$out/stderr"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
check "raymarch directional" 0 "$bin" render "$src/tests/scenes/sun-clear-air.json" --mode raymarch -o "$out/dir.pfm"
if grep -q "warning" "$out/stderr"; then echo "FAIL: raymarch directional: warned"; cat "$out/stderr"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
check "render sun ISS" 0 "$bin" render "$src/tests/scenes/ref-sun-window.json" --width 32 --height 18 -o "$out/dir.pfm"
check "render sun and lamp ISS in a bounded medium" 0 "$bin" render window --width 32 --height 18 -o "$out/dir.pfm"
check "render bounded medium" 0 "$bin" render "$src/tests/scenes/all-features.json" --no-iss --width 16 --height 12 -o "$out/dir.pfm"
check "render bounded medium ISS, light outside" 0 "$bin" render "$src/tests/scenes/ref-bounds-light-outside.json" --width 16 --height 12 -o "$out/dir.pfm"
# sunlight in a medium that ends: the reference renders it, with and without ISS
check "reference sun" 0 "$bin" reference "$src/tests/scenes/ref-sun-window.json" --no-iss -o "$out/sun-ref.pfm"
if grep -q "warning" "$out/stderr"; then echo "FAIL: reference sun: warned"; cat "$out/stderr"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
check "reference sun with ISS" 0 "$bin" reference "$src/tests/scenes/ref-sun-window.json" --iss-unoccluded --width 6 --height 4 -o "$out/sun-ref.pfm"
if grep -q "warning" "$out/stderr"; then echo "FAIL: reference sun with ISS: warned"; cat "$out/stderr"; fails=$((fails + 1)); else passes=$((passes + 1)); fi
check "reference spot with ISS" 0 "$bin" reference "$src/tests/scenes/spot-and-point.json" --iss-unoccluded --width 16 --height 12 -o "$out/spot-ref.pfm"
check "reference bad format" 2 "$bin" reference "$src/tests/scenes/ref-overlap.json" --no-iss --width 4 --height 4 -o "$out/x.bmp"
check "reference help" 0 "$bin" reference --help

# render: headless GL
check "render scatter" 0 "$bin" render "$src/tests/scenes/gl-glow.json" --mode scatter --width 32 --height 24 -o "$out/gl.pfm"
expect_text "render names the GL renderer" "$out/stdout" "32x24 on "
check "render png" 0 "$bin" render fig1 --mode scatter --width 32 --height 18 -o "$out/gl.png" --exposure 3
expect_text "render: a fixed exposure is said" "$out/stdout" "exposure 3$"
# automatic exposure (the default for PNG): the same scene with every radiance x1000 gets
# 1/1000 of the exposure (test_image checks that the PNGs agree to one level)
check "render auto exposure" 0 "$bin" render "$src/tests/scenes/exposure-x1.json" --width 64 --height 36 -o "$out/e1.png"
e1=$(sed -n 's/.*exposure \([0-9.e+-]*\) (automatic).*/\1/p' "$out/stdout")
check "render auto exposure x1000" 0 "$bin" render "$src/tests/scenes/exposure-x1000.json" --width 64 --height 36 -o "$out/e1000.png"
e1000=$(sed -n 's/.*exposure \([0-9.e+-]*\) (automatic).*/\1/p' "$out/stdout")
if awk -v a="$e1" -v b="$e1000" 'BEGIN { r = a / b / 1000; exit !(a > 0 && b > 0 && r > 0.99 && r < 1.01) }'; then
    passes=$((passes + 1)); else echo "FAIL: auto exposure: $e1 and $e1000 are not 1000 apart"; fails=$((fails + 1)); fi
check "render bad exposure" 2 "$bin" render fig1 --exposure 0 -o "$out/gl.png"
expect_text "bad exposure named" "$out/stderr" "--exposure: expected a number > 0 or 'auto', got '0'"
check "render full" 0 "$bin" render "$src/tests/scenes/ref-overlap.json" --width 32 --height 24 -o "$out/gl2.pfm"
check "render bad mode" 2 "$bin" render fig1 --mode fancy -o "$out/gl2.pfm"
expect_text "bad mode named" "$out/stderr" "--mode: expected all, full, classic, scatter, raymarch, froxel; got 'fancy'"
check "render raymarch" 0 "$bin" render "$src/tests/scenes/ref-overlap.json" --mode raymarch --steps 8 --shadow-map 64 --width 32 --height 24 -o "$out/rm.pfm"
check "render froxel" 0 "$bin" render "$src/tests/scenes/ref-overlap.json" --mode froxel --froxels 8x6x4 --width 32 --height 24 -o "$out/fx.pfm"
check "render bad steps" 2 "$bin" render fig1 --mode raymarch --steps 0 -o "$out/rm.pfm"
expect_text "bad steps named" "$out/stderr" "--steps: expected an integer in"
check "render bad grid" 2 "$bin" render fig1 --mode froxel --froxels 10x10 -o "$out/fx.pfm"
expect_text "bad grid named" "$out/stderr" "--froxels: expected a grid WxHxD"
check "render --dss exact" 0 "$bin" render "$src/tests/scenes/ref-overlap.json" --dss exact --width 32 --height 24 -o "$out/dss-exact.pfm"
check "render --dss table" 0 "$bin" render "$src/tests/scenes/ref-overlap.json" --dss table --width 32 --height 24 -o "$out/dss-table.pfm"
check "render bad --dss" 2 "$bin" render fig1 --dss fancy -o "$out/x.pfm"
expect_text "bad dss named" "$out/stderr" "--dss: expected table or exact"
check "render all modes" 0 "$bin" render fig1 --mode all --width 16 --height 9 -o "$out/modes.pfm"
expect_text "three side by side" "$out/stdout" "48x9"
mkdir -p "$out/frames"
check "render frames" 0 "$bin" render fig1 --width 16 --height 9 --frames 3 --fps 2 -o "$out/frames/f%04d.pfm"
for f in f0000 f0001 f0002; do
    if [ -s "$out/frames/$f.pfm" ]; then passes=$((passes + 1)); else echo "FAIL: frame $f missing"; fails=$((fails + 1)); fi
done
check "frames need a pattern" 2 "$bin" render fig1 --frames 3 -o "$out/frames/nopattern.png"
expect_text "pattern named" "$out/stderr" "one %d or %04d"
check "render help" 0 "$bin" render --help

# outputs: parent folders are made (a fresh clone has no out/), a failed write says why
rm -rf "$out/new"
check "render makes the output's folders" 0 "$bin" render fig1 --width 16 --height 9 -o "$out/new/a/b/fig.png"
if [ -s "$out/new/a/b/fig.png" ]; then passes=$((passes + 1)); else echo "FAIL: render into new folders wrote nothing"; fails=$((fails + 1)); fi
check "reference makes the output's folders" 0 "$bin" reference fig1 --no-iss --width 8 --height 6 -o "$out/new/r/ref.pfm"
check "frames make their folder" 0 "$bin" render fig1 --width 16 --height 9 --frames 2 -o "$out/new/frames/f%04d.png"
if [ -s "$out/new/frames/f0001.png" ]; then passes=$((passes + 1)); else echo "FAIL: frames into a new folder"; fails=$((fails + 1)); fi
check "tables make nested folders" 0 "$bin" tables -o "$out/new/t/u" --rays 200 --surface-points 1
check "compare error map makes its folder" 0 "$bin" compare "$out/gl.pfm" "$out/gl.pfm" --error-map "$out/new/e/map.png"
touch "$out/new/file"
check "a file where a folder must go" 1 "$bin" render fig1 --width 16 --height 9 -o "$out/new/file/x.png"
expect_text "the folder failure names the path and why" "$out/stderr" "new/file/x.png: cannot create its folder: Not a directory"
mkdir -p "$out/new/ro" && chmod 555 "$out/new/ro"
if [ "$(id -u)" -ne 0 ]; then
    check "an unwritable folder" 1 "$bin" render fig1 --width 16 --height 9 -o "$out/new/ro/x.png"
    expect_text "the write failure says why" "$out/stderr" "cannot write PNG: Permission denied"
fi
if [ -w /dev/full ]; then
    ln -sf /dev/full "$out/new/full.png"
    check "a full disk" 1 "$bin" render fig1 --width 16 --height 9 -o "$out/new/full.png"
    expect_text "the disk-full failure says why" "$out/stderr" "cannot write PNG: No space left on device"
fi
chmod 755 "$out/new/ro"

# medium overrides: every value given is checked (-0.5 and -1 were taken as "not given",
# 1e39 rendered NaN)
check "negative extinction refused" 2 "$bin" render fig1 --extinction -0.5 --width 8 --height 6 -o "$out/x.pfm"
expect_text "negative extinction named" "$out/stderr" "medium.extinction (r): expected a number in"
check "negative albedo refused" 2 "$bin" render fig1 --albedo -1 --width 8 --height 6 -o "$out/x.pfm"
expect_text "negative albedo named" "$out/stderr" "medium.albedo (r): expected a number in .0, 1., got -1"
check "huge extinction refused" 2 "$bin" render fig1 --extinction 1e39 --width 8 --height 6 -o "$out/x.pfm"
expect_text "huge extinction named" "$out/stderr" "extinction"

# each light's reach and the engines' baselines: bad values refused, naming the option
check "negative cutoff refused" 2 "$bin" render street-16 --cutoff -1 --width 8 --height 6 -o "$out/x.pfm"
expect_text "negative cutoff named" "$out/stderr" "--cutoff: expected a radiance >= 0 (W/(m^2 sr)), got '-1'"
check "a cutoff renders" 0 "$bin" render street-16 --cutoff 1e-3 --no-iss --width 16 --height 9 -o "$out/x.pfm"
check "march downsample 5 refused" 2 "$bin" render fig1 --mode raymarch --march-downsample 5 --width 8 --height 6 -o "$out/x.pfm"
check "froxel tile 1 refused" 2 "$bin" render fig1 --mode froxel --froxel-tile 1 --width 8 --height 6 -o "$out/x.pfm"
check "an unknown shadow method refused" 2 "$bin" render fig1 --shadows maps --width 8 --height 6 -o "$out/x.pfm"
expect_text "the shadow methods named" "$out/stderr" "--shadows: expected exact, sorted or map, got 'maps'"
check "view: an unknown shadow method refused" 2 "$bin" view fig1 --shadows maps
expect_text "view: the shadow methods named" "$out/stderr" "tyndall view: --shadows: expected exact, sorted or map, got 'maps'"
check "shadows from maps render" 0 "$bin" render fig1 --shadows map --shadow-map 64 --no-iss --width 16 --height 9 -o "$out/x.pfm"

# messages that misled: an unknown scene lists the built-ins; an unknown image format is
# a usage error (status 2) found before rendering
check "unknown scene" 2 "$bin" render nosuch --width 8 --height 6 -o "$out/x.pfm"
expect_text "unknown scene lists the built-ins" "$out/stderr" "nosuch: not a built-in scene (the built-ins: fig1, paper-1, .*), nor a file: No such file or directory"
check "render to jpg" 2 "$bin" render fig1 --width 8 --height 6 -o "$out/x.jpg"
expect_text "jpg named" "$out/stderr" "-o: '.*x.jpg': unknown image format (expected .png, .pfm or .hdr)"
check "reference to jpg" 2 "$bin" reference fig1 --width 8 --height 6 -o "$out/x.jpg"
check "error map to jpg" 2 "$bin" compare "$out/gl.pfm" "$out/gl.pfm" --error-map "$out/x.jpg"

echo "cli: $passes passed, $fails failed"
[ "$fails" -eq 0 ]
