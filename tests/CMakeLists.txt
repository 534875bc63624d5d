find_package(GTest REQUIRED)
include(GoogleTest)

# kickgas_test(NAME SOURCES... LABEL l [FAST_FILTER pattern]): one GoogleTest binary, registered
# with ctest under label l; the tests matching FAST_FILTER are registered a second time, prefixed
# "fast.", under label "fast" (the subset CI runs). gtest_discover_tests cannot pass a list of
# labels through, hence the second registration.
function(kickgas_test name)
  cmake_parse_arguments(KT "" "LABEL;FAST_FILTER" "SOURCES" ${ARGN})
  add_executable(${name} ${KT_SOURCES})
  target_link_libraries(${name} PRIVATE kickgas_core kickgas_warnings GTest::gtest GTest::gtest_main)
  # A hung unit or fast test fails after 5 minutes rather than ctest's default 25 (each takes
  # seconds); the physics tests keep the default.
  set(timeout 1500)
  if(KT_LABEL STREQUAL "unit")
    set(timeout 300)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${KT_LABEL} TIMEOUT ${timeout} DISCOVERY_TIMEOUT 60)
  if(KT_FAST_FILTER)
    gtest_discover_tests(${name} TEST_FILTER "${KT_FAST_FILTER}" TEST_PREFIX "fast."
                         PROPERTIES LABELS fast TIMEOUT 300 DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

kickgas_test(test_theory SOURCES test_theory.cpp LABEL unit)
kickgas_test(test_engine SOURCES test_engine.cpp LABEL unit)
kickgas_test(test_rng SOURCES test_rng.cpp LABEL unit)
kickgas_test(test_drift_kick SOURCES test_drift_kick.cpp LABEL unit)
kickgas_test(test_chord_sweep SOURCES test_chord_sweep.cpp LABEL unit)
kickgas_test(test_event_queue SOURCES test_event_queue.cpp LABEL unit)
kickgas_test(test_physics SOURCES test_physics.cpp LABEL physics FAST_FILTER "FastPhysics.*")
kickgas_test(test_observables SOURCES test_observables.cpp LABEL unit)
kickgas_test(test_physics_observables SOURCES test_physics_observables.cpp LABEL physics FAST_FILTER "DrivenState.*:StronglyInelastic.*:ContactDivergence.*")
kickgas_test(test_result_file SOURCES test_result_file.cpp LABEL unit)
kickgas_test(test_summary_json SOURCES test_summary_json.cpp LABEL unit)
target_link_libraries(test_summary_json PRIVATE nlohmann_json::nlohmann_json)
# Validation against the paper, kinetic theory and the hard-sphere equation of state; the fast
# subsets (FastDriven.*, Fast3D.*) run in CI. The rotation guards on a two-particle encounter.
kickgas_test(test_physics_driven SOURCES test_physics_driven.cpp LABEL physics FAST_FILTER "FastDriven.*")
kickgas_test(test_physics_3d SOURCES test_physics_3d.cpp LABEL physics FAST_FILTER "Fast3D.*:Kolafa.*")
kickgas_test(test_guards SOURCES test_guards.cpp LABEL unit)
kickgas_test(test_pair_scene SOURCES test_pair_scene.cpp LABEL unit)
kickgas_test(test_exact_sum SOURCES test_exact_sum.cpp LABEL unit)
kickgas_test(test_reduction SOURCES test_reduction.cpp LABEL unit)
kickgas_test(test_locality SOURCES test_locality.cpp LABEL unit)

# Checkpoint/restart: bit-identical results after SIGTERM and SIGKILL.
add_test(NAME checkpoint_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(checkpoint_resume PROPERTIES LABELS "unit" TIMEOUT 300)

# Same configuration and seed on 1 and 2 ranks: bit-identical result files.
add_test(NAME ranks_bit_identical COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ranks_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(ranks_bit_identical PROPERTIES LABELS "unit" TIMEOUT 300)
# kickgas pair: 1 vs 2 ranks, merge of halves, bad input.
add_test(NAME pair_ranks_and_merge COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pair_test.sh $<TARGET_FILE:kickgas> ranks)
add_test(NAME pair_bad_input COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pair_test.sh $<TARGET_FILE:kickgas> input)
set_tests_properties(pair_ranks_and_merge pair_bad_input PROPERTIES LABELS "unit" TIMEOUT 120)

# ---- Analysis and job scripts (analysis/, jobs/; docs/analysis.md, docs/jobs.md) -------------
# analysis: the Python analysis on synthetic result files, jobs/run_table.sh with a stand-in
# binary, and tiny real 2D and 3D runs (a failed run is a failure; skipped without KICKGAS_BINARY).
add_test(NAME analysis COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/analysis/test_analysis.py)
set_tests_properties(analysis PROPERTIES LABELS unit TIMEOUT 600
                     ENVIRONMENT "KICKGAS_BINARY=$<TARGET_FILE:kickgas>;MPLBACKEND=Agg")
# speed_accuracy: the speed-accuracy study's smoke table through jobs/speed_accuracy.sh and
# analysis/speed_accuracy.py (docs/speed-vs-accuracy.md); about 10 s of CPU.
add_test(NAME speed_accuracy COMMAND ${CMAKE_SOURCE_DIR}/tests/speed_accuracy_test.sh $<TARGET_FILE:kickgas>)
set_tests_properties(speed_accuracy PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "KICKGAS_BINARY=$<TARGET_FILE:kickgas>;MPLBACKEND=Agg")
# slurm: starts a private munged/slurmctld/slurmd, submits a job array and its merge (needs root
# and KICKGAS_WITH_SLURM=1 scripts/install-deps.sh; exit 77 = skipped). Run it with ctest -L slurm;
# keep it out of the default set with ctest -L unit or ctest -LE slurm.
add_test(NAME slurm COMMAND ${CMAKE_SOURCE_DIR}/tests/slurm/run_slurm_test.sh)
set_tests_properties(slurm PROPERTIES LABELS slurm TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
                     ENVIRONMENT "KICKGAS_BINARY=$<TARGET_FILE:kickgas>")

# The extremes suite: FastExtremes.* also run in CI (label "fast").
kickgas_test(test_extremes SOURCES test_extremes.cpp LABEL extremes FAST_FILTER "FastExtremes.*")

# The result file written collectively by 2 ranks: test_result_file's Parallel.* tests under
# mpiexec (the binary has its own main with MPI_Init).
add_test(NAME result_file_2ranks
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe
                 $<TARGET_FILE:test_result_file> --gtest_filter=Parallel.*)
set_tests_properties(result_file_2ranks PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")

# Target precision (--target-stderr, --max-walltime, kickgas plan) and the refusal to overwrite a
# result file: one ctest per part of tests/target_test.sh, each a few seconds.
foreach(part reach walltime ranks resume badinput overwrite plan)
  add_test(NAME target_${part} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/target_test.sh $<TARGET_FILE:kickgas> ${part})
  set_tests_properties(target_${part} PROPERTIES LABELS "unit" TIMEOUT 120)
endforeach()

# Error bars: the batch-correlation verdict on synthetic series and the coverage of the energy
# balance's error bar over independent short runs (BatchCheck.*, CoverageFast.* also in CI).
kickgas_test(test_coverage SOURCES test_coverage.cpp LABEL physics FAST_FILTER "BatchCheck.*:CoverageFast.*")

# H5MD particles groups and the movie (docs/output-format.md "Particles", docs/analysis.md "Movie"):
# MDAnalysis reads a 3D trajectory, the 2D layout against H5MD 1.1 with h5py (1 vs 2 ranks, merge),
# a few movie frames, bad input. One ctest per part of tests/particles_test.sh, each a few seconds.
foreach(part mdanalysis layout movie badinput)
  add_test(NAME particles_${part} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/particles_test.sh $<TARGET_FILE:kickgas> ${part})
  set_tests_properties(particles_${part} PROPERTIES LABELS "fast" TIMEOUT 120)
endforeach()
# The noise-path engine against the explicit one (FastNoisePath.* in CI, the statistical grid
# NoisePathPhysics.* under physics).
kickgas_test(test_noise_path SOURCES test_noise_path.cpp LABEL physics FAST_FILTER "FastNoisePath.*")
# The bridge engine: its law, bounds and books (FastBridge.* in CI), and the statistical grid
# against the explicit engine (BridgePhysics.* under physics).
kickgas_test(test_bridge SOURCES test_bridge.cpp LABEL physics FAST_FILTER "FastBridge.*")
# The run-time-chosen AVX kernels leave with the vector registers' upper halves clean (a missing
# vzeroupper halved the explicit engine's speed at K = 10 on Zen 5): their disassembly checked.
add_test(NAME avx_kernels_vzeroupper COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_vzeroupper.py $<TARGET_FILE:kickgas>)
set_tests_properties(avx_kernels_vzeroupper PROPERTIES LABELS "fast" TIMEOUT 60)
