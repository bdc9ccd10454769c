cmake_minimum_required(VERSION 3.25)
project(cdlab VERSION 0.2.0 LANGUAGES C CXX)

# cdlab: a testbed for cross-directional control of sheet and film processes.
# Dependency direction (docs/DESIGN.md §1): core -> config -> component libraries (and their
# scenario glue) -> DDS layer -> nodes; experiment, dashboard and orchestrator on top; tests
# last.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every library is position-independent: the installed controller SDK is a shared library
# built from the same static component libraries.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Every executable (nodes, tests, benchmarks) lands in build/bin, so nodes find each other.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CDLAB_WERROR "Treat compiler warnings as errors" OFF)
option(CDLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CDLAB_BUILD_TESTS "Build the test suite" ON)
option(CDLAB_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(CDLAB_FUZZ "Build the libFuzzer targets (clang; docs/FUZZING.md)" OFF)

# One interface target carries the project's warning and sanitizer flags; every cdlab target
# links it so the flags are set in one place.
add_library(cdlab_options INTERFACE)
target_compile_options(cdlab_options INTERFACE -Wall -Wextra -Wpedantic)
if(CDLAB_WERROR)
  target_compile_options(cdlab_options INTERFACE -Werror)
endif()
if(CDLAB_SANITIZE)
  target_compile_options(cdlab_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(cdlab_options INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED COMPONENTS cvode nvecserial sunlinsoldense sunmatrixdense)
find_package(CycloneDDS REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# cpp-httplib (Debian's libcpp-httplib-dev, compiled library): the dashboard's HTTP server.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)

if(CDLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(CDLAB_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Folders in dependency order; each holds a pure library and (where it has one) a thin node.
# CDLAB_SKIP lists folders to leave out (development builds of one component).
set(CDLAB_SKIP "" CACHE STRING "Folders (and tests/, bench/ subfolders) to leave out")
foreach(dir core config idl plant identifier controller experiment dashboard orchestrator)
  if(NOT dir IN_LIST CDLAB_SKIP AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

include(cmake/install.cmake)

if(CDLAB_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CDLAB_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
# Fuzz targets: their corpus replays are unit tests in every build; the libFuzzer binaries only
# with CDLAB_FUZZ.
if((CDLAB_FUZZ OR CDLAB_BUILD_TESTS) AND NOT "fuzz" IN_LIST CDLAB_SKIP)
  add_subdirectory(fuzz)
endif()
