# ibl: the two commands users need on a fresh Debian 12 machine.
#   make demo   installs missing packages, builds, converts the forest probe
#               into every layout and writes a contact sheet
#   make test   installs missing packages, builds, runs every test (Release),
#               then the unit tests once under ASan + UBSan
#   make bench  the benchmarks (not part of the tests)
#   make fuzz   the libFuzzer targets of fuzz/ (clang, own build folder),
#               FUZZ_SECONDS each (not part of the tests)
JOBS   ?= 2
BUILD  ?= build
ASAN   ?= build-asan
FUZZ   ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?= fuzz_probe fuzz_queries fuzz_scene
DEMO   ?= demo-out
CMAKE_FLAGS ?=

.PHONY: all setup build demo test test-release test-asan bench fuzz install clean

all: build

setup:
	@bash scripts/setup.sh

$(BUILD)/CMakeCache.txt: | setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: setup $(BUILD)/CMakeCache.txt
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD)/tools/ibl $(DEMO)

test: test-release test-asan

test-release: build
	@cd $(BUILD) && ctest -j $(JOBS) --output-on-failure --timeout 600

# The unit tests once more with AddressSanitizer + UndefinedBehaviorSanitizer
# (Debug-free optimised build so it fits the time budget; slow sweeps
# excluded), as $(JOBS) GoogleTest shards in parallel.
test-asan: setup
	@cmake -S . -B $(ASAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIBL_SANITIZE=ON -DIBL_BUILD_BENCH=OFF $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(ASAN) -j $(JOBS) --target ibl_tests
	@cd $(ASAN) && ASAN_OPTIONS=detect_leaks=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  bash $(CURDIR)/scripts/run_shards.sh $(JOBS) ./tests/ibl_tests --gtest_brief=1 --gtest_filter='-$(ASAN_SKIP)'

# The two 4096x2048 accuracy sweeps run in the Release pass only: under the
# sanitizers they take minutes and add no code paths the other tests miss.
ASAN_SKIP = Convert.EnergyKeptWithRealSizeSun:Convert.CheckerDoesNotAlias:Convert.CheckerDoesNotAliasIntoOctahedralAndParaboloid:Convert.CheckerDoesNotAliasAtAQuarter

bench: build
	@bash scripts/setup.sh bench
	@bash bench/startup.sh $(BUILD)/tools/ibl
	@$(BUILD)/bench/ibl_bench
	@bash bench/compare_exrenvmap.sh $(BUILD)/tools/ibl $(BUILD)/bench-tmp
	@$(BUILD)/tools/ibl bench integrate --quick --out $(BUILD)/bench-integrate
	@bash bench/filter_bench.sh $(BUILD)/tools/ibl $(BUILD)/bench-filter
	@bash bench/compare_cmgen.sh $(BUILD)/tools/ibl $(BUILD)/bench-cmgen
	@bash bench/render_bench.sh $(BUILD)/tools/ibl $(BUILD)/bench-render
	@bash bench/spheres_error.sh $(BUILD)/tools/ibl $(BUILD)/bench-spheres --width 700 --target 0.5%
	@$(BUILD)/tools/ibl bench render --quick --out $(BUILD)/bench-render-error

# libFuzzer (clang, coverage + ASan + UBSan) on the probe readers and layout
# detection, the --queries CSV and the scene file: libibl, libibl/scene and
# the targets only (no GL, tests or benchmarks). See fuzz/run.sh.
fuzz:
	@bash scripts/setup.sh fuzz
	@cmake -S . -B $(FUZZ) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIBL_FUZZ=ON \
	  -DIBL_BUILD_TESTS=OFF -DIBL_BUILD_BENCH=OFF -DIBL_BUILD_GL=OFF $(CMAKE_FLAGS) >/dev/null
	@nice cmake --build $(FUZZ) -j $(JOBS) --target $(FUZZ_TARGETS)
	@bash fuzz/run.sh $(FUZZ) $(FUZZ_SECONDS) $(FUZZ_TARGETS)

install: build
	@cmake --install $(BUILD)

clean:
	rm -rf $(BUILD) $(ASAN) $(FUZZ) $(DEMO)
