cmake_minimum_required(VERSION 3.25)
project(peptflow VERSION 0.1.0 DESCRIPTION "Positron Emission Particle Tracking for tumbling mills"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PEPTFLOW_BUILD_TESTS "Build the tests" ON)
option(PEPTFLOW_BUILD_APPS "Build the peptflow command-line tool" ON)
option(PEPTFLOW_NATIVE "Optimise for this machine's processor (-march=native)" OFF)
option(PEPTFLOW_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; instruments the library)" OFF)
option(PEPTFLOW_WERROR "Treat compiler warnings in peptflow's own code as errors (CI turns it on)" OFF)

include(GNUInstallDirs)

# Every dependency is a Debian package installed by scripts/install-deps.sh.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
# The library reads experiment configurations with it; the CLI parses its flags with it.
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)

# Warnings on, for our own targets only.
add_library(peptflow_warnings INTERFACE)
target_compile_options(peptflow_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
                       -Wno-missing-field-initializers)  # designated initializers may omit defaulted members
if(PEPTFLOW_WERROR)
  target_compile_options(peptflow_warnings INTERFACE -Werror)
endif()
if(PEPTFLOW_NATIVE)
  target_compile_options(peptflow_warnings INTERFACE -march=native)
endif()

if(PEPTFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PEPTFLOW_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++; scripts/install-fuzz-deps.sh)")
  endif()
  # Everything, the library included, is instrumented for coverage and sanitised; only the
  # fuzz targets link the libFuzzer driver (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(lib)
if(PEPTFLOW_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(PEPTFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PEPTFLOW_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# `cpack --config build/CPackConfig.cmake`: the Debian package of everything installed.
include(cmake/packaging.cmake)
