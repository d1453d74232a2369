# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.18)
project(polyell VERSION 0.1.0 LANGUAGES CXX)

option(POLYELL_BUILD_TESTS "Build the C++ tests and register pytest / YADE tests with ctest" ON)
option(POLYELL_BUILD_PYTHON "Build the pybind11 module and the polyell Python package" ON)
option(POLYELL_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(POLYELL_OPENMP "Parallelise engines with OpenMP" ON)
option(POLYELL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(POLYELL_WERROR "Treat compiler warnings as errors" OFF)
option(POLYELL_YADE "Build the YADE plugin (skipped with a message when yade or its headers are missing)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_library(polyell_warnings INTERFACE)
target_compile_options(polyell_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(POLYELL_WERROR)
  target_compile_options(polyell_warnings INTERFACE -Werror)
endif()
# Flags every polyell target carries (linked PUBLIC so tests inherit them).
add_library(polyell_options INTERFACE)
if(POLYELL_SANITIZE)
  target_compile_options(polyell_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(polyell_options INTERFACE -fsanitize=address,undefined)
endif()

if(POLYELL_OPENMP)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
endif()

add_subdirectory(pkg)

if(POLYELL_BUILD_PYTHON)
  add_subdirectory(py)
endif()

if(POLYELL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(POLYELL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
