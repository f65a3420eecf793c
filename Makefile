# xiray: `make demo` and `make test` install what is missing, configure, build and run.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?=

.PHONY: all deps configure build test test-slow demo clean

all: build

deps:
	bash scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -LE slow

test-slow: build
	cd $(BUILD) && ctest --output-on-failure -L slow

demo: build
	bash scripts/demo.sh $(BUILD)

clean:
	rm -rf $(BUILD)
