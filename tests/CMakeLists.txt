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
kickgas_test(test_physics SOURCES test_physics.cpp LABELS physics)
kickgas_test(test_observables SOURCES test_observables.cpp LABELS unit)
kickgas_test(test_physics_observables SOURCES test_physics_observables.cpp LABELS physics)
kickgas_test(test_result_file SOURCES test_result_file.cpp LABELS unit)

# Checkpoint/restart: bit-identical results after SIGTERM and SIGKILL (lead's test).
add_test(NAME checkpoint_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(checkpoint_resume PROPERTIES LABELS "unit" TIMEOUT 300)

# Same configuration and seed on 1 and 2 ranks: bit-identical result files (lead's test).
add_test(NAME ranks_bit_identical COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ranks_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(ranks_bit_identical PROPERTIES LABELS "unit" TIMEOUT 300)
