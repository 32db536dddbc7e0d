# The README's two commands: `make demo` and `make test`.
# Both install missing Debian packages first, then configure and build with CMake.
BUILD      ?= build
ASAN_BUILD ?= build-asan
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_ARGS ?=

FUZZ_BUILD   ?= build-fuzz
FUZZ_SECONDS ?= 60
# the mesh-file fuzzer mostly exercises assimp, which tyndall cannot fix: a fixed seed
# keeps CI's run reproducible (FUZZ_MESH_SEED=0: a new one each run, to explore)
FUZZ_MESH_SEED ?= 1

.PHONY: all deps build demo test sanitize fuzz soak clean

all: build

deps:
	@sh scripts/ensure-deps.sh

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTYN_WERROR=ON $(CMAKE_ARGS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

# The demo: fig1 in the three modes side by side (the paper's Figure 1, out/fig1.png), the
# street lamps' spot cones (out/street.png), sunbeams through a room's windows
# (out/window.png), a moving light as frames (out/anim/) and as out/anim.mp4 (ffmpeg), and the model's tables
# as heat maps with their measured error (out/tables/). The commands make their folders.
demo: build
	$(BUILD)/tyndall render fig1 --mode all --exposure 3 -o out/fig1.png
	$(BUILD)/tyndall render street --exposure 3 -o out/street.png
	$(BUILD)/tyndall render window --iss occluded --exposure 3 -o out/window.png
	$(BUILD)/tyndall render fig1 --width 320 --height 180 --exposure 3 --frames 24 --fps 6 -o out/anim/frame%04d.png
	ffmpeg -loglevel error -y -framerate 6 -i out/anim/frame%04d.png -pix_fmt yuv420p out/anim.mp4
	@echo out/anim.mp4
	$(BUILD)/tyndall tables -o out/tables

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The GL renderer for SOAK_FRAMES frames of a changing scene (tests/soak.c): no GL error,
# no NaN, no growth of GL objects or resident memory after the first 100 frames.
SOAK_FRAMES ?= 10000
soak: build
	$(BUILD)/tests/soak $(SOAK_FRAMES)

# Unit tests under AddressSanitizer + UndefinedBehaviorSanitizer. They look for memory
# errors and undefined behaviour; the accuracy claims run at full size in `make test`,
# so the two longest suites use fewer random rays and surface points here.
sanitize: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DTYN_WERROR=ON -DTYN_SANITIZE=ON $(CMAKE_ARGS)
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	    TYN_TEST_RAYS=20000 TYN_TEST_SURFACE_POINTS=8 ctest --output-on-failure -j $(JOBS) -L unit

# Under libFuzzer (clang, ASan + UBSan), FUZZ_SECONDS each: the scene reader, from the
# seed corpus in tests/fuzz/corpus plus every scene file of the repository; then the
# mesh-file path (glTF, GLB, OBJ through assimp), from the small self-contained model
# files (scripts/fuzz-mesh-corpus.sh). assimp's own leaks are suppressed (full stacks, so
# that the suppression can see them: tests/fuzz/lsan-assimp.supp).
fuzz: deps
	CC=clang cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Debug -DTYN_WERROR=ON -DTYN_SANITIZE=ON -DTYN_FUZZ=ON \
	    -DTYN_BUILD_TESTS=OFF $(CMAKE_ARGS)
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_scene fuzz_mesh
	mkdir -p $(FUZZ_BUILD)/corpus
	cp tests/fuzz/corpus/* scenes/*.json tests/scenes/*.json tests/scenes-bad/*.json $(FUZZ_BUILD)/corpus/
	ASAN_OPTIONS=detect_leaks=1 $(FUZZ_BUILD)/fuzz_scene -max_total_time=$(FUZZ_SECONDS) -max_len=16384 \
	    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 $(FUZZ_BUILD)/corpus
	sh scripts/fuzz-mesh-corpus.sh $(FUZZ_BUILD)/corpus-mesh
	ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=0 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/fuzz/lsan-assimp.supp \
	    $(FUZZ_BUILD)/fuzz_mesh -seed=$(FUZZ_MESH_SEED) -max_total_time=$(FUZZ_SECONDS) -max_len=16384 -timeout=10 -rss_limit_mb=2048 \
	    -print_final_stats=1 $(FUZZ_BUILD)/corpus-mesh

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD) out
