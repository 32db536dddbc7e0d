#!/bin/sh
# Claim: `cmake --install` puts the static and shared libraries, the headers, the
# command, the example, a pkg-config file and a CMake package in place; the embedding
# example builds against that installed copy alone (warnings as errors) through
# pkg-config (the shared library) and through find_package (tyndall::tyndall, shared, and
# tyndall::tyndall_static), runs its --help, and without a display says so and exits 2;
# a user of the model alone links only -ltyndall -lm (no EGL, Embree or assimp on its
# link line: they are Requires.private / Libs.private).
# usage: test_install.sh BUILD_DIR SOURCE_DIR OUT_DIR
set -u
build=$1 src=$2 out=$3
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
rm -rf "$out" && mkdir -p "$out"
cmake --install "$build" --prefix "$out/prefix" > "$out/install.log" 2>&1 || { cat "$out/install.log"; echo "FAIL: cmake --install"; exit 1; }
pc=$(find "$out/prefix" -name tyndall.pc | head -1)
[ -n "$pc" ] || { echo "FAIL: no tyndall.pc installed"; exit 1; }
for f in include/tyndall/gl.h include/tyndall/scene.h include/tyndall/model.h bin/tyndall lib/libtyndall.a \
         lib/libtyndall.so lib/cmake/tyndall/tyndallConfig.cmake share/tyndall/examples/fog_over_my_scene.c; do
    [ -e "$out/prefix/$f" ] || fail "$f not installed"
done
export PKG_CONFIG_PATH="$(dirname "$pc")"
flags=$(pkg-config --cflags --libs tyndall glfw3 epoxy) || { echo "FAIL: pkg-config tyndall"; exit 1; }
case "$flags" in *"$out/prefix"*) ;; *) fail "pkg-config does not point into the installed prefix: $flags" ;; esac
# the source tree's headers must not be what it compiles against
libdir=$(pkg-config --variable=libdir tyndall)
cc -std=c17 -Wall -Wextra -Werror -o "$out/fog" "$src/examples/fog_over_my_scene.c" $flags -Wl,-rpath,"$libdir" \
    > "$out/cc.log" 2>&1 || { cat "$out/cc.log"; fail "the example does not build against the installed copy"; }
ldd "$out/fog" 2>/dev/null | grep -q "libtyndall.so.0 => $out/prefix" || fail "the pkg-config build does not use the installed shared library"
model_libs=$(pkg-config --libs tyndall)
case "$model_libs" in *embree*|*assimp*|*EGL*|*epoxy*) fail "pkg-config --libs tyndall names private dependencies: $model_libs" ;; esac
cc -std=c17 -Wall -Werror -o "$out/model_only" "$src/tests/install-client/model_only.c" $(pkg-config --cflags tyndall) \
    $model_libs -Wl,-rpath,"$libdir" > "$out/cc-model.log" 2>&1 || { cat "$out/cc-model.log"; fail "a model-only user does not link"; }
[ -x "$out/model_only" ] && { "$out/model_only" > "$out/model.txt" 2>&1 || fail "model-only user: exit $?"; }
# find_package: the shared and the static targets
cmake -S "$src/tests/install-client" -B "$out/client" -DCMAKE_PREFIX_PATH="$out/prefix" \
    -DEXAMPLE="$src/examples/fog_over_my_scene.c" -DCMAKE_C_FLAGS="-Wall -Wextra -Werror" > "$out/client.log" 2>&1 \
    && cmake --build "$out/client" >> "$out/client.log" 2>&1 || { cat "$out/client.log"; fail "find_package(tyndall) build"; }
for exe in fog_shared fog_static; do
    [ -x "$out/client/$exe" ] || { fail "find_package: $exe not built"; continue; }
    "$out/client/$exe" --help > "$out/$exe.txt" 2>&1 || fail "find_package $exe --help: exit $?"
    grep -q usage "$out/$exe.txt" || fail "find_package $exe --help prints no usage"
done
ldd "$out/client/fog_static" 2>/dev/null | grep -q libtyndall && fail "tyndall::tyndall_static links the shared library"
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
