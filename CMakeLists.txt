cmake_minimum_required(VERSION 3.20)
project(xiray VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(XIRAY_WERROR "Treat warnings as errors" ON)
add_compile_options(-Wall -Wextra)
if(XIRAY_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(Catch2 2 REQUIRED)

# Every target includes from the repository root: #include "core/element.h".
include_directories(${CMAKE_SOURCE_DIR})

add_subdirectory(core)
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
