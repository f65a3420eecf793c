# libFuzzer targets (configure with -DXIRAY_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ in a build folder
# of its own). The parsers and the core code they call are compiled once more into an
# instrumented library (coverage + address/undefined sanitizers), so the rest of the tree need
# not build with clang.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "XIRAY_FUZZ needs clang++ (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(XIRAY_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)

add_library(xiray_fuzz_parsers STATIC
  ${CMAKE_SOURCE_DIR}/core/bernstein.cpp
  ${CMAKE_SOURCE_DIR}/core/coordinate_system.cpp
  ${CMAKE_SOURCE_DIR}/core/element.cpp
  ${CMAKE_SOURCE_DIR}/core/basis_conversion.cpp
  ${CMAKE_SOURCE_DIR}/core/field.cpp
  ${CMAKE_SOURCE_DIR}/core/model.cpp
  ${CMAKE_SOURCE_DIR}/formats/atomic_file.cpp
  ${CMAKE_SOURCE_DIR}/formats/base64.cpp
  ${CMAKE_SOURCE_DIR}/formats/vtu_lagrange.cpp
  ${CMAKE_SOURCE_DIR}/formats/vtu_data_array.cpp
  ${CMAKE_SOURCE_DIR}/formats/vtu_reader.cpp
  ${CMAKE_SOURCE_DIR}/formats/vtu_writer.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_basis.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_reader.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_tokenizer.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_headers.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_parser.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_theta.cpp
  ${CMAKE_SOURCE_DIR}/formats/ex_assembler.cpp
)
target_compile_options(xiray_fuzz_parsers PRIVATE ${XIRAY_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
target_link_libraries(xiray_fuzz_parsers PUBLIC Eigen3::Eigen Threads::Threads
                      tinyxml2::tinyxml2 ZLIB::ZLIB)

foreach(target fuzz_vtu fuzz_ex)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE ${XIRAY_FUZZ_FLAGS} -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE ${XIRAY_FUZZ_FLAGS} -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE xiray_fuzz_parsers)
endforeach()
