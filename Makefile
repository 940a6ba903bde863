# The two set-up commands: `make demo` and `make test`. Both install missing Debian packages
# (bootstrap.sh), configure and build first.
BUILD_DIR ?= build
JOBS ?= 2
BUILD_TYPE ?= Release
GENERATOR := $(shell command -v ninja >/dev/null 2>&1 && echo Ninja || echo "Unix Makefiles")

.PHONY: all deps npm-deps configure build test demo bench paper-bench format clean

all: build

deps:
	./bootstrap.sh

configure: deps
	@if [ ! -f $(BUILD_DIR)/CMakeCache.txt ]; then \
	  cmake -S . -B $(BUILD_DIR) -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=$(BUILD_TYPE); \
	fi

build: configure
	cmake --build $(BUILD_DIR) -j$(JOBS)

# The tests' independent readers (tests/npm), installed from the committed lock file.
npm-deps: deps
	@if [ ! -f tests/npm/node_modules/.package-lock.json ] || \
	    [ tests/npm/package-lock.json -nt tests/npm/node_modules/.package-lock.json ]; then \
	  npm ci --prefix tests/npm --no-audit --no-fund; \
	fi

test: build npm-deps
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

demo: build
	$(BUILD_DIR)/components/narrate launch components/launch/stack.yaml

bench: build npm-deps
	$(BUILD_DIR)/tests/narrate_bench_mpc
	$(BUILD_DIR)/tests/narrate_bench_tracker
	$(BUILD_DIR)/tests/narrate_bench_sim
	$(BUILD_DIR)/tests/narrate_bench_perception
	$(BUILD_DIR)/tests/narrate_bench_closed_loop
	$(BUILD_DIR)/tests/narrate_bench_dds
	node tests/bench/bench_bag.mjs --narrate $(BUILD_DIR)/components/narrate

# The paper's Tables I and II: 6 tasks x 50 episodes, with and without the OD constraints.
paper-bench: build
	$(BUILD_DIR)/components/narrate bench --runs 50 --out bench-results
	$(BUILD_DIR)/components/narrate bench --runs 50 --objective-only --out bench-results-objective-only

format:
	git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR)
