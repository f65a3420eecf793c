cmake_minimum_required(VERSION 3.20)
project(xiray VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(XIRAY_WERROR "Treat warnings as errors" ON)
add_compile_options(-Wall -Wextra)
# GCC 12 reports -Wrestrict false positives inside libstdc++ for `"literal" + std::string` at -O3
# (GCC bug 105651); it is not a defect of ours, so that one warning is off for GCC 12 only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(XIRAY_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
# -DXIRAY_MPI=ON: the distributed precompute (docs/distributed.md). Parallel and serial HDF5
# cannot be mixed in one process, so then every target that uses HDF5 links the MPI flavour.
option(XIRAY_MPI "Build the MPI precompute (mpirun -np N xiray-precompute) with parallel HDF5" OFF)
if(XIRAY_MPI)
  find_package(MPI REQUIRED COMPONENTS C CXX)
  set(HDF5_PREFER_PARALLEL TRUE)
  if(NOT HDF5_ROOT AND EXISTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/hdf5/openmpi)
    set(HDF5_ROOT /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/hdf5/openmpi)
  endif()
  # The C API only (the deprecated MPI C++ bindings are not linked).
  add_compile_definitions(XIRAY_MPI OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
endif()
find_package(HDF5 REQUIRED COMPONENTS C)
if(XIRAY_MPI AND NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "XIRAY_MPI needs parallel HDF5 (libhdf5-openmpi-dev); found ${HDF5_C_LIBRARIES}")
endif()
find_package(flann REQUIRED)
find_package(Vulkan REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# Every target includes from the repository root: #include "core/element.h".
include_directories(${CMAKE_SOURCE_DIR})

add_subdirectory(core)
add_subdirectory(formats)
# precompute/ and runtime/ join the build once they hold code.
foreach(dir precompute runtime)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(tools)
option(XIRAY_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang++)" OFF)
if(XIRAY_FUZZ)
  add_subdirectory(fuzz)
endif()

enable_testing()
add_subdirectory(tests)
