# UFM-HIL: real-time control stack and plant simulator for a moving-base underwater flexible
# manipulator. See README.md for the layout and ../shared/SPEC.md for the engineering reference.
cmake_minimum_required(VERSION 3.25)
project(ufm_hil VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(UFM_WERROR "Treat warnings as errors (on in CI)" OFF)
option(UFM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(UFM_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; implies ASan + UBSan)" OFF)
option(UFM_COVERAGE "Instrument for gcov branch coverage (tools/coverage)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(UfmWarnings)
include(UfmLcm)
include(UfmTesting)

# The tools' interpreter: the virtual environment made by tools/bootstrap.
set(UFM_VENV ${CMAKE_CURRENT_SOURCE_DIR}/.venv)
find_program(UFM_PYTHON python PATHS ${UFM_VENV}/bin NO_DEFAULT_PATH)
if(NOT UFM_PYTHON)
  message(FATAL_ERROR "no ${UFM_VENV}/bin/python: run ./tools/bootstrap first")
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(CHECK REQUIRED IMPORTED_TARGET check)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

enable_testing()

add_subdirectory(lcmtypes)
add_subdirectory(model)
add_subdirectory(common)
add_subdirectory(protocol)
add_subdirectory(controller)
add_subdirectory(plant_sim)
add_subdirectory(tools)
add_subdirectory(tests)

ufm_write_bench_list()
