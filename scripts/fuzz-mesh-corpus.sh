#!/bin/sh
# The seed corpus of fuzz_mesh (tests/fuzz/fuzz_mesh.c) in folder $1: the repository's
# glTF and OBJ test files and assimp-testmodels' small self-contained ones (no external
# .bin), each prefixed with the byte that picks its extension (g .gltf, b .glb, o .obj).
set -eu
out=$1
src=$(cd "$(dirname "$0")/.." && pwd)
models=/usr/share/assimp/models
mkdir -p "$out"
i=0
for f in "$src"/tests/scenes/data/*.gltf "$src"/tests/scenes/data/*.obj "$src"/tests/scenes-bad/data/*.obj \
         $(find "$models/glTF2" "$models/OBJ" -type f \( -name '*.gltf' -o -name '*.glb' -o -name '*.obj' \) -size -16k 2>/dev/null); do
    case $f in
        *.gltf) grep -q '"uri" *: *"[^d]' "$f" && continue; p=g ;; # external buffers or images: not self-contained
        *.glb) p=b ;;
        *) p=o ;;
    esac
    i=$((i + 1))
    { printf '%s' "$p"; cat "$f"; } > "$out/seed-$i"
done
echo "fuzz_mesh corpus: $i files in $out"
