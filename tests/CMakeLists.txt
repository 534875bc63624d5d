find_package(GTest REQUIRED)
include(GoogleTest)

# kickgas_test(NAME SOURCES... [LABELS l1 l2]): one GoogleTest binary, registered with ctest.
function(kickgas_test name)
  cmake_parse_arguments(KT "" "" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${KT_SOURCES})
  target_link_libraries(${name} PRIVATE kickgas_core kickgas_warnings GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS "${KT_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

kickgas_test(test_theory SOURCES test_theory.cpp LABELS unit)
kickgas_test(test_engine SOURCES test_engine.cpp LABELS unit)
kickgas_test(test_rng SOURCES test_rng.cpp LABELS unit)
kickgas_test(test_physics SOURCES test_physics.cpp LABELS physics fast)
kickgas_test(test_observables SOURCES test_observables.cpp LABELS unit)
kickgas_test(test_physics_observables SOURCES test_physics_observables.cpp LABELS physics fast)
kickgas_test(test_result_file SOURCES test_result_file.cpp LABELS unit)

# Checkpoint/restart: bit-identical results after SIGTERM and SIGKILL (lead's test).
add_test(NAME checkpoint_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(checkpoint_resume PROPERTIES LABELS "unit" TIMEOUT 300)

# Same configuration and seed on 1 and 2 ranks: bit-identical result files (lead's test).
add_test(NAME ranks_bit_identical COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ranks_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(ranks_bit_identical PROPERTIES LABELS "unit" TIMEOUT 300)

# ---- Analysis and job scripts (analysis/, jobs/; docs/analysis.md, docs/jobs.md) -------------
# analysis: the Python analysis on synthetic result files, jobs/run_table.sh with a stand-in
# binary, and a tiny real run when kickgas run --output works (skipped, with the reason, before).
add_test(NAME analysis COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/analysis/test_analysis.py)
set_tests_properties(analysis PROPERTIES LABELS unit TIMEOUT 600
                     ENVIRONMENT "KICKGAS_BINARY=$<TARGET_FILE:kickgas>;MPLBACKEND=Agg")
# slurm: starts a private munged/slurmctld/slurmd, submits a job array and its merge (needs root
# and KICKGAS_WITH_SLURM=1 scripts/install-deps.sh; exit 77 = skipped). Run it with ctest -L slurm;
# keep it out of the default set with ctest -L unit or ctest -LE slurm.
add_test(NAME slurm COMMAND ${CMAKE_SOURCE_DIR}/tests/slurm/run_slurm_test.sh)
set_tests_properties(slurm PROPERTIES LABELS slurm TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
                     ENVIRONMENT "KICKGAS_BINARY=$<TARGET_FILE:kickgas>")

# The extremes suite (lead's): FastExtremes.* also run in CI (label "fast").
add_executable(test_extremes test_extremes.cpp)
target_link_libraries(test_extremes PRIVATE kickgas_core kickgas_warnings GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_extremes TEST_FILTER "FastExtremes.*" TEST_PREFIX "" PROPERTIES LABELS "extremes;fast" DISCOVERY_TIMEOUT 60)
gtest_discover_tests(test_extremes TEST_FILTER "Extremes.*" TEST_PREFIX "slow." PROPERTIES LABELS "extremes" DISCOVERY_TIMEOUT 60)

# The result file written collectively by 2 ranks: test_result_file's Parallel.* tests under
# mpiexec (result-file helper's test; the binary has its own main with MPI_Init).
add_test(NAME result_file_2ranks
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe
                 $<TARGET_FILE:test_result_file> --gtest_filter=Parallel.*)
set_tests_properties(result_file_2ranks PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
