# One Catch2 executable per source folder; ctest runs each without the [slow] cases.
# `make test-slow` (or ctest -L slow) runs the [slow] cases too.
add_library(xiray_catch_main STATIC catch_main.cpp)
target_link_libraries(xiray_catch_main PUBLIC Catch2::Catch2)

function(xiray_test_executable name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE xiray_catch_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    XIRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    XIRAY_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
    XIRAY_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} "~[slow]")
  add_test(NAME ${name}_slow COMMAND ${name} "[slow]")
  set_tests_properties(${name}_slow PROPERTIES LABELS slow)
endfunction()

xiray_test_executable(xiray_tests_core
  SOURCES
    core/test_bernstein.cpp
    core/test_edges.cpp
    core/test_newton.cpp
  LIBS xiray_core)

xiray_test_executable(xiray_tests_builtin
  SOURCES
    core/test_builtin.cpp
    core/test_volume.cpp
    core/test_newton_models.cpp
  LIBS xiray_core)

xiray_test_executable(xiray_tests_render
  SOURCES
    core/test_render_core.cpp
    core/test_preintegration.cpp
    runtime/test_reference.cpp
    runtime/test_surface.cpp
  LIBS xiray_runtime xiray_formats xiray_core)

xiray_test_executable(xiray_tests_vtu
  SOURCES
    formats/test_vtu.cpp
    formats/test_vtu_reader.cpp
  LIBS xiray_formats xiray_core ZLIB::ZLIB)

xiray_test_executable(xiray_tests_corpus_replay
  SOURCES
    formats/test_corpus_replay.cpp
  LIBS xiray_formats xiray_core)

xiray_test_executable(xiray_tests_ex
  SOURCES
    formats/test_ex_reader.cpp
    formats/test_ex_writer.cpp
    formats/test_ex_bad_input.cpp
  LIBS xiray_formats xiray_core)

xiray_test_executable(xiray_tests_geometry
  SOURCES
    core/test_geometry.cpp
    core/test_segments.cpp
    core/test_refine.cpp
  LIBS xiray_core)

xiray_test_executable(xiray_tests_gpu
  SOURCES
    runtime/test_vulkan_context.cpp
    runtime/test_gpu_differential.cpp
    runtime/test_gpu_differential_frame.cpp
    runtime/test_gpu_differential_segment.cpp
    runtime/test_vulkan_depth_peeling.cpp
    runtime/test_vulkan_direct.cpp
    runtime/test_vulkan_proxy.cpp
    runtime/test_vulkan_proxy_lookup.cpp
    runtime/proxy_test_tables.cpp
    runtime/test_vulkan_resample.cpp
  LIBS xiray_runtime xiray_core)
# The runtime does not link the precompute; the proxy tests build their tables with it.
target_link_libraries(xiray_tests_gpu PRIVATE xiray_precompute)

xiray_test_executable(xiray_tests_proxy
  SOURCES
    core/test_proxy.cpp
    precompute/test_precompute.cpp
    precompute/test_precompute_repeatable.cpp
    formats/test_proxy_cache.cpp
  LIBS xiray_precompute xiray_formats xiray_core hdf5::hdf5)

xiray_test_executable(xiray_tests_resample
  SOURCES
    precompute/test_resample_grid.cpp
    tools/test_xiray_render_cli.cpp
    tools/test_cli_outputs.cpp
    formats/test_cache_integrity.cpp
  LIBS xiray_precompute xiray_formats xiray_core hdf5::hdf5)
add_dependencies(xiray_tests_resample xiray-render xiray-precompute xiray-convert xiray-inspect)

xiray_test_executable(xiray_tests_bench
  SOURCES
    tools/test_bench.cpp
    ../tools/bench_plot.cpp
  LIBS xiray_formats xiray_core nlohmann_json::nlohmann_json)
add_dependencies(xiray_tests_bench xiray-bench)

xiray_test_executable(xiray_tests_viewer
  SOURCES
    tools/test_viewer.cpp
  LIBS xiray_view_core xiray_runtime xiray_formats xiray_core)
add_dependencies(xiray_tests_viewer xiray-view xiray-render xiray-precompute)

# The distributed precompute (-DXIRAY_MPI=ON only): runs mpirun -np 1 and 2 of xiray-precompute.
if(XIRAY_MPI)
  xiray_test_executable(xiray_tests_mpi
    SOURCES
      precompute/test_mpi_precompute.cpp
    LIBS xiray_precompute xiray_formats xiray_core hdf5::hdf5)
  target_compile_definitions(xiray_tests_mpi PRIVATE
    XIRAY_PRECOMPUTE_EXE="$<TARGET_FILE:xiray-precompute>")
  add_dependencies(xiray_tests_mpi xiray-precompute)
endif()
