# libFuzzer targets (docs/development.md "Fuzzing"): fuzz_g2o, fuzz_toro, fuzz_isam, fuzz_format and
# fuzz_engines. Needs clang (Debian's clang-14 and libclang-rt-14-dev) and LOOPBENCH_SANITIZE=ON, so that the
# whole build has ASan and UBSan; the loopbench libraries get coverage instrumentation here.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "LOOPBENCH_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++-14")
endif()
if(NOT LOOPBENCH_SANITIZE)
  message(FATAL_ERROR "LOOPBENCH_FUZZ needs -DLOOPBENCH_SANITIZE=ON (ASan and UBSan everywhere)")
endif()

# Coverage for the code under test (the sanitizer runtimes provide the callbacks to other programs).
target_compile_options(loopbench_core PRIVATE -fsanitize=fuzzer-no-link)

# The harnesses, also compiled into the corpus replay test (tests/CMakeLists.txt).
add_library(loopbench_fuzz_harness STATIC harness_readers.cc harness_engines.cc)
target_link_libraries(loopbench_fuzz_harness PUBLIC loopbench::core)
target_compile_options(loopbench_fuzz_harness PRIVATE -fsanitize=fuzzer-no-link)
loopbench_warnings(loopbench_fuzz_harness)

foreach(name g2o toro isam format engines)
  add_executable(fuzz_${name} entry.cc)
  target_compile_definitions(fuzz_${name} PRIVATE LOOPBENCH_FUZZ_TARGET="${name}")
  target_link_libraries(fuzz_${name} PRIVATE loopbench_fuzz_harness)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  loopbench_warnings(fuzz_${name})
endforeach()
