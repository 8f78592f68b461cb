# ptpb - quick start: `make demo`, then `make test`.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DEMO_SCENE ?= scenes/cornell_fog.json
DEMO_OUT ?= out/demo

.PHONY: all deps build native demo test test-sanitize bench bench-native clean python fuzz fuzz-build

all: build

deps:
	@tools/deps.sh

$(BUILD)/Makefile: CMakeLists.txt
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/Makefile
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/ptpb render $(DEMO_SCENE) -o $(DEMO_OUT)
	@echo
	@echo "Demo done. PNG frames:   $(DEMO_OUT)/frames/"
	@echo "           steady image: $(DEMO_OUT)/steady.png"
	@echo "           cube (NumPy): $(DEMO_OUT)/transient.npy"

# build-native: the same, tuned for this CPU (-O3 -march=native); not portable
native: deps
	cmake -S . -B build-native -DCMAKE_BUILD_TYPE=Release -DPTPB_NATIVE=ON
	cmake --build build-native -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# test-sanitize: ASan + UBSan, PTPB_QUICK=1 (fewer samples; each code path once), then
# the fuzzers (tools/fuzz.sh --ci). OpenVDB stays out: media/vdb.cpp alone takes 100 s to
# compile with the sanitizers and -g, and the grid code it feeds is the same as .vol's.
test-sanitize: deps
	cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPTPB_SANITIZE=ON -DPTPB_OPENVDB=OFF
	cmake --build build-sanitize -j $(JOBS)
	cd build-sanitize && PTPB_QUICK=1 ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure -j $(JOBS)
	@if tools/fuzz.sh --check; then $(FUZZ_CONFIGURE) && $(FUZZ_COMPILE) && tools/fuzz.sh --ci; \
	else echo "make test-sanitize: no clang with libFuzzer; the fuzz run is skipped (make fuzz installs it)"; fi

# libFuzzer targets (tests/fuzz, docs/hardening.md): clang, in build-fuzz/; run them
# with tools/fuzz.sh [SECONDS]. test-sanitize runs tools/fuzz.sh --ci when clang is there.
FUZZ_CONFIGURE = cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	-DPTPB_FUZZ=ON -DPTPB_WERROR=OFF -DPTPB_OPENVDB=OFF -DPTPB_HDF5=OFF -DPTPB_MPI=OFF
FUZZ_COMPILE = cmake --build build-fuzz -j $(JOBS) --target fuzz_scene fuzz_mesh fuzz_render_dir
fuzz: deps
	@tools/deps.sh clang libomp-dev
	$(FUZZ_CONFIGURE)
	$(FUZZ_COMPILE)
	@echo "Built build-fuzz/fuzz_{scene,mesh,render_dir}; run them: tools/fuzz.sh [SECONDS] (default 60 each)"

fuzz-build:
	$(FUZZ_CONFIGURE)
	$(FUZZ_COMPILE)

# The Python module (python/, docs/python.md): build/python/ptpb*.so, for the python3 that
# has numpy (CMake picks it; see python/CMakeLists.txt). Use: PYTHONPATH=build/python.
python: deps $(BUILD)/Makefile
	cmake --build $(BUILD) -j $(JOBS) --target ptpb_python || { echo "make python: failed; is there a python3" \
	  "with numpy and Python.h? (tools/deps.sh installs python3-dev python3-numpy; see CMake's messages)" >&2; exit 1; }
	@echo "Built $(BUILD)/python/ for $$(cat $(BUILD)/python/interpreter.txt); use it as:"
	@echo "  PYTHONPATH=$(BUILD)/python $$(cat $(BUILD)/python/interpreter.txt) -c 'import ptpb'"

bench: build
	bench/run.sh $(BUILD)

bench-native: native
	bench/run.sh build-native

clean:
	rm -rf $(BUILD) build-sanitize build-native build-fuzz
