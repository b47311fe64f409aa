include(GoogleTest)

# Test-only code (the treemap's dense oracle): loopbench::test_support.
add_subdirectory(support)

# Labels. Every test is either "unit" (in-process, one component) or "integration" (runs a program, or
# several components end to end); tests that take more than about 10 s (Release, 2 cores) are also "slow".
#   ctest --test-dir build -L unit          only the unit tests (likewise -L integration, -L slow)
#   ctest --test-dir build -LE slow         all but the slow ones
# A gtest binary's tests are unit unless LOOPBENCH_LABELS_<binary> says otherwise: pairs of a gtest filter
# (positive patterns, ':'-separated) and its labels ('+'-joined), the first matching pair winning.
set(LOOPBENCH_LABELS_cli_test "*" integration)
set(LOOPBENCH_LABELS_render_test "*Cli.*" integration)
set(LOOPBENCH_LABELS_frames_test "*Cli.*" integration)
set(LOOPBENCH_LABELS_treemap_frames_test "*Cli.*" integration)
set(LOOPBENCH_LABELS_million_world_test "MillionWorld.Cli*" integration)
set(LOOPBENCH_LABELS_treemap_building_laps_test "*" integration)
set(LOOPBENCH_LABELS_treemap_building_quality_test "*" integration)
set(LOOPBENCH_LABELS_million_loop_json_test "MillionLoop.QuickMatchesCeres" integration+slow "*" integration)
set(LOOPBENCH_LABELS_optima_test "*" integration)
set(LOOPBENCH_LABELS_video_test "*" integration)
set(LOOPBENCH_LABELS_sgd_state_test "*Cli.*" integration)

# loopbench_discover(NAME): gtest_discover_tests with the labels above. Several labels go on through a
# ctest include file, as gtest_discover_tests passes a property's value on as one word.
function(loopbench_discover name)
  set(groups ${LOOPBENCH_LABELS_${name}})
  set(seen "")
  set(multi "")
  list(LENGTH groups n)
  foreach(i RANGE 0 ${n} 2)
    if(i EQUAL n)  # the rest: unit
      set(filter "*")
      set(labels unit)
    else()
      list(GET groups ${i} filter)
      math(EXPR j "${i} + 1")
      list(GET groups ${j} labels)
    endif()
    set(selection "${filter}")
    if(seen)
      string(APPEND selection "-${seen}")
    endif()
    string(REPLACE "+" ";" labels "${labels}")
    list(GET labels 0 first)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${selection}" TEST_LIST ${name}_${i}_tests
                         PROPERTIES LABELS ${first})
    list(LENGTH labels count)
    if(count GREATER 1)
      string(APPEND multi "foreach(t IN LISTS ${name}_${i}_tests)\n"
                          "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\")\nendforeach()\n")
    endif()
    if(seen)
      string(APPEND seen ":${filter}")
    else()
      set(seen "${filter}")
    endif()
  endforeach()
  if(multi)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake "${multi}")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  endif()
endfunction()

# loopbench_test(NAME): one gtest binary per NAME.cc, linked to the core library and gtest_main.
function(loopbench_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE loopbench::core loopbench::sim GTest::gtest GTest::gtest_main
                                        ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE LOOPBENCH_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  loopbench_warnings(${name})
  loopbench_discover(${name})
endfunction()

loopbench_test(geometry_test)
loopbench_test(problem2d_test)
loopbench_test(chi2_test)
loopbench_test(iterative_test)
loopbench_test(g2o_test)
loopbench_test(toro_test)
loopbench_test(isam_test)
loopbench_test(format_test)
loopbench_test(extreme_values_test)
# The fuzz harnesses (fuzz/) on the regression corpus tests/corpus/: inputs they once crashed or hung on.
loopbench_test(corpus_replay_test)
target_sources(corpus_replay_test PRIVATE ${PROJECT_SOURCE_DIR}/fuzz/harness_readers.cc
                                          ${PROJECT_SOURCE_DIR}/fuzz/harness_engines.cc)
target_include_directories(corpus_replay_test PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
target_compile_definitions(corpus_replay_test PRIVATE LOOPBENCH_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
loopbench_test(initialise_test)
loopbench_test(ground_truth_test loopbench_ceres_objects GTest::gmock)  # the module's internals
loopbench_test(incremental_start_test)
# Ceres' optimum on the public M3500 and Intel files, read from ../shared/data (skipped without them).
loopbench_test(optima_test)
target_compile_definitions(optima_test PRIVATE LOOPBENCH_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
loopbench_test(report_test loopbench::report)
loopbench_test(small_world_test)

# The command-line front end, run as a user would.
loopbench_test(cli_test)
target_compile_definitions(cli_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>")
add_dependencies(cli_test loopbench)

# Map rendering (OSMesa, libpng) and the render / video commands.
find_package(PNG REQUIRED)
loopbench_test(render_test)
target_link_libraries(render_test PRIVATE loopbench::plots PNG::PNG)
target_compile_definitions(render_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>")
add_dependencies(render_test loopbench)

# loopbench video with the real ffmpeg (skipped without it), and its exit codes.
loopbench_test(video_test)
target_link_libraries(video_test PRIVATE loopbench::plots)
target_compile_definitions(video_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>")
add_dependencies(video_test loopbench)

# Olson 2006: worlds, engines and baselines.
loopbench_test(manhattan_test)
loopbench_test(building_test)
loopbench_test(million_world_test)
target_compile_definitions(million_world_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>")
add_dependencies(million_world_test loopbench)
loopbench_test(gauss_seidel_test)
loopbench_test(mlr_test)
loopbench_test(sgd_test)
loopbench_test(sgd_incremental_test)
loopbench_test(sgd_state_test)  # the global and relative state spaces; --state
target_compile_definitions(sgd_state_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>")
add_dependencies(sgd_state_test loopbench)
loopbench_test(lumped_test)
loopbench_test(sgd_store_test)  # the compact store, streamed from the Manhattan generator

# Frese 2006: the treemap backend.
loopbench_test(treemap_backend_test loopbench::test_support)
loopbench_test(treemap_driver_test loopbench::test_support)
loopbench_test(ekf_test)
loopbench_test(cekf_test)  # the compressed EKF against the full EKF
loopbench_test(engine_registry_test)
# The gn and auto engines against Ceres; the public files from ../shared/data (skipped without them).
loopbench_test(gn_test)
target_compile_definitions(gn_test PRIVATE LOOPBENCH_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
loopbench_test(quality_test)
target_link_libraries(quality_test PRIVATE loopbench::complexity)

# The performance gate (scripts/bench_compare.py), with Debian's python3 and python3-scipy (setup.sh).
add_test(NAME BenchCompare.Gate COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_compare_test.py)
set_tests_properties(BenchCompare.Gate PROPERTIES LABELS "integration;slow")
# The gate's self-test on the real suite: unchanged code passes, perf_suite_slow and a changed counter fail.
if(LOOPBENCH_BUILD_BENCHMARKS)
  add_test(NAME BenchCompare.SelfTest
           COMMAND ${CMAKE_COMMAND} -E env BUILD_DIR=${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/scripts/bench.sh
                   selftest --no-build --out ${CMAKE_CURRENT_BINARY_DIR}/bench_selftest)
  set_tests_properties(BenchCompare.SelfTest PROPERTIES LABELS "integration;slow" TIMEOUT 900 RUN_SERIAL ON)
endif()
loopbench_test(treemap_structure_test)
loopbench_test(chunked_vector_test)  # an internal header of core
target_include_directories(chunked_vector_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
loopbench_test(rotate_leaf_test)  # an internal header of core
target_include_directories(rotate_leaf_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
loopbench_test(treemap_laps_test loopbench::test_support)
loopbench_test(treemap_storage_test loopbench::test_support)
loopbench_test(treemap_relinearize_test)  # fluid relinearisation against Ceres' optimum
loopbench_test(treemap_rotation_test loopbench::test_support)  # exact rotation of joined leaves

# Video frames: the iteration observer, FrameWriter, and the --frames options of solve and olson2006.
loopbench_test(frames_test)
target_link_libraries(frames_test PRIVATE loopbench::plots loopbench::olson2006 PNG::PNG nlohmann_json::nlohmann_json)
target_compile_definitions(frames_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>")
add_dependencies(frames_test loopbench)
# Treemap's growing-map frames: the step observer, TreemapFrameWriter, solve and treemap_building --frames.
loopbench_test(treemap_frames_test)
target_link_libraries(treemap_frames_test PRIVATE loopbench::plots loopbench::experiments_common loopbench::treemap_building PNG::PNG
                                                  nlohmann_json::nlohmann_json)
target_compile_definitions(treemap_frames_test PRIVATE LOOPBENCH_CLI="$<TARGET_FILE:loopbench>"
                                                       LOOPBENCH_TREEMAP_BUILDING="$<TARGET_FILE:treemap_building>")
add_dependencies(treemap_frames_test loopbench treemap_building)
# plots/ draws any engine's map and includes no engine: they reach it through plots/map_snapshot.h.
add_test(NAME Plots.IncludesNoEngineHeader
         COMMAND /bin/sh -c "! grep -rnE 'include [<\"]loopbench/(treemap|sgd|relax|ekf|ceres|engine)/' plots")
set_tests_properties(Plots.IncludesNoEngineHeader PROPERTIES WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} LABELS unit)
# treemap_building --laps: the repeated tour and its per-lap worst-case cost.
loopbench_test(treemap_building_laps_test)
target_link_libraries(treemap_building_laps_test PRIVATE loopbench::treemap_building)
# treemap_building's map quality: every map against the converged optimum, beside dead reckoning's.
loopbench_test(treemap_building_quality_test)
target_link_libraries(treemap_building_quality_test PRIVATE loopbench::treemap_building)

# The chart scripts (plots/charts), with Debian's python3 and python3-matplotlib; skipped without matplotlib.
add_test(NAME Charts.Python COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/charts_test.py)
set_tests_properties(Charts.Python PROPERTIES SKIP_RETURN_CODE 77 LABELS "integration;slow")

# experiments/olson2006: each map against the optimum (Delta chi2 per dof, aligned RMS) at the panels' budgets.
loopbench_test(olson2006_test)
target_link_libraries(olson2006_test PRIVATE loopbench::olson2006)

# experiments/olson2007: the batch-every-k method against Ceres, and Run on a generated world (a second).
loopbench_test(olson2007_test)
target_link_libraries(olson2007_test PRIVATE loopbench::olson2007)

# million_loop's JSON layout on one story (a few seconds), and its quick mode against Ceres (about a minute
# in Release; skipped under the sanitizers, where it takes several minutes and parses nothing).
loopbench_test(million_loop_json_test)
target_link_libraries(million_loop_json_test PRIVATE loopbench::million_loop)
if(LOOPBENCH_SANITIZE)
  target_compile_definitions(million_loop_json_test PRIVATE LOOPBENCH_SANITIZED=1)
endif()
add_test(NAME MillionLoop.RejectsBadOptions COMMAND million_loop --towers 0 --out ${CMAKE_CURRENT_BINARY_DIR}/x)
set_tests_properties(MillionLoop.RejectsBadOptions PROPERTIES PASS_REGULAR_EXPRESSION "million_loop: towers must be"
                                                          LABELS integration)
