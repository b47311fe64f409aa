cmake_minimum_required(VERSION 3.22)
project(loopbench VERSION 0.1.0 LANGUAGES CXX)

# The switches (see README "Build options").
option(BUILD_TESTING "Build the GoogleTest suite" ON)
option(LOOPBENCH_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(LOOPBENCH_SANITIZE "Build everything with AddressSanitizer + UBSan" OFF)
option(LOOPBENCH_WERROR "Treat warnings as errors" OFF)
option(LOOPBENCH_FUZZ "Build the libFuzzer targets in fuzz/ (clang, with LOOPBENCH_SANITIZE)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(LoopbenchWarnings)
include(LoopbenchSanitizers)

# Debian 12 packages only (scripts/setup.sh installs them); nothing is fetched.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)

include(LoopbenchProvenance)

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(plots)
add_subdirectory(experiments)
add_subdirectory(apps/loopbench)

if(BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(LOOPBENCH_FUZZ)
  add_subdirectory(fuzz)
endif()

if(LOOPBENCH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
