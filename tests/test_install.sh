#!/bin/sh
# Claim: `cmake --install` puts the library, its headers, the command and a pkg-config
# file in place, and the embedding example builds against that installed copy alone
# (warnings as errors), runs its --help, and without a display says so and exits 2.
# usage: test_install.sh BUILD_DIR SOURCE_DIR OUT_DIR
set -u
build=$1 src=$2 out=$3
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rm -rf "$out" && mkdir -p "$out"
cmake --install "$build" --prefix "$out/prefix" > "$out/install.log" 2>&1 || { cat "$out/install.log"; echo "FAIL: cmake --install"; exit 1; }
pc=$(find "$out/prefix" -name tyndall.pc | head -1)
[ -n "$pc" ] || { echo "FAIL: no tyndall.pc installed"; exit 1; }
for f in include/tyndall/gl.h include/tyndall/scene.h include/tyndall/model.h bin/tyndall; do
    [ -e "$out/prefix/$f" ] || fail "$f not installed"
done
export PKG_CONFIG_PATH="$(dirname "$pc")"
flags=$(pkg-config --cflags --libs tyndall glfw3 epoxy) || { echo "FAIL: pkg-config tyndall"; exit 1; }
case "$flags" in *"$out/prefix"*) ;; *) fail "pkg-config does not point into the installed prefix: $flags" ;; esac
# the source tree's headers must not be what it compiles against
cc -std=c17 -Wall -Wextra -Werror -o "$out/fog" "$src/examples/fog_over_my_scene.c" $flags > "$out/cc.log" 2>&1 \
    || { cat "$out/cc.log"; fail "the example does not build against the installed copy"; }
if [ -x "$out/fog" ]; then
    "$out/fog" --help > "$out/help.txt" 2>&1 || fail "example --help: exit $?"
    grep -q "usage" "$out/help.txt" || fail "example --help prints no usage"
    env -u DISPLAY -u WAYLAND_DISPLAY "$out/fog" --frames 1 > "$out/nodisplay.txt" 2>&1
    rc=$?
    [ "$rc" -eq 2 ] || fail "example without a display: exit $rc, expected 2"
    grep -q "tyndall render" "$out/nodisplay.txt" || fail "example without a display does not name tyndall render"
fi
"$out/prefix/bin/tyndall" --version > /dev/null 2>&1 || fail "installed tyndall --version"
echo "install: $fails failed"
[ "$fails" -eq 0 ]
