# xiray: `make demo` and `make test` install what is missing, configure, build and run.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?=
# The MPI build (docs/distributed.md): only xiray-precompute and its test are built there.
MPI_BUILD ?= build-mpi

.PHONY: all deps configure build test test-mpi test-slow demo clean

all: build

deps:
	bash scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -LE slow
	$(MAKE) test-mpi

# mpirun refuses root unless told; CI runs as root.
test-mpi: deps
	cmake -S . -B $(MPI_BUILD) -DXIRAY_MPI=ON $(CMAKE_FLAGS)
	cmake --build $(MPI_BUILD) -j$(JOBS) --target xiray-precompute xiray_tests_mpi
	cd $(MPI_BUILD) && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
	  ctest --output-on-failure -R '^xiray_tests_mpi$$'

test-slow: build
	cd $(BUILD) && ctest --output-on-failure -L slow

demo: build
	bash scripts/demo.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(MPI_BUILD)
