add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE kickgas_core kickgas_warnings)
add_executable(bench_long bench_long.cpp)
target_link_libraries(bench_long PRIVATE kickgas_core kickgas_warnings)
add_executable(bench_observables bench_observables.cpp)
target_link_libraries(bench_observables PRIVATE kickgas_core kickgas_warnings)
add_executable(bench_pair bench_pair.cpp)
target_link_libraries(bench_pair PRIVATE kickgas_core kickgas_warnings)
add_executable(bench_normal bench_normal.cpp)
target_link_libraries(bench_normal PRIVATE kickgas_core kickgas_warnings)

# The benchmark's command line (no timing): --help lists the cases; an unknown case or an option
# without a value is refused, rather than running every case for minutes.
add_test(NAME bench_engine_help COMMAND bench_engine --help)
set_tests_properties(bench_engine_help PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "large_K10_3d_N1048576")
add_test(NAME bench_engine_unknown_case COMMAND bench_engine --case no_such_case)
set_tests_properties(bench_engine_unknown_case PROPERTIES LABELS unit WILL_FAIL TRUE)
add_test(NAME bench_engine_missing_value COMMAND bench_engine --case)
set_tests_properties(bench_engine_missing_value PROPERTIES LABELS unit WILL_FAIL TRUE)
