# Benchmarks (issue 7). Not tests: they report, nothing asserts on time. The only ctest here is a
# smoke test that the benchmark runs and prints valid JSON.
add_executable(quadsim_bench quadsim_bench.cpp alloc_counter.cpp)
target_link_libraries(quadsim_bench PRIVATE quadsim_core CLI11::CLI11 ${CMAKE_DL_LIBS})
target_compile_options(quadsim_bench PRIVATE -Wall -Wextra)
target_compile_definitions(quadsim_bench PRIVATE QUADSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Export the interposed malloc/calloc/realloc/free so that calls from the SUNDIALS shared libraries
# bind to the counting versions too (alloc_counter.cpp).
set_target_properties(quadsim_bench PROPERTIES ENABLE_EXPORTS ON)

# Falsification benchmark (issue 17): flights to the first violation per search method, ARCH-COMP style.
# Counts flights, not time; run by hand (docs/performance.md "Falsification"), never as a test.
add_executable(quadsim_falsify_bench falsify_bench.cpp)
target_link_libraries(quadsim_falsify_bench PRIVATE quadsim_core CLI11::CLI11)
target_compile_options(quadsim_falsify_bench PRIVATE -Wall -Wextra)

# Rare-event estimates (issue 17): cross-entropy importance sampling against brute-force Monte-Carlo on
# RK4 flights. Counts flights; run by hand (docs/performance.md "Rare-event estimates"), never as a test.
add_executable(quadsim_importance_bench importance_bench.cpp)
target_link_libraries(quadsim_importance_bench PRIVATE quadsim_core CLI11::CLI11)
target_compile_options(quadsim_importance_bench PRIVATE -Wall -Wextra)

# The top level adds this directory before its enable_testing(); tests are only generated for
# directories where testing is enabled, so enable it here too (same condition as the top level).
if(QUADSIM_BUILD_TESTS)
  enable_testing()
  add_test(NAME bench_smoke
           COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:quadsim_bench>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.cmake)
  set_tests_properties(bench_smoke PROPERTIES LABELS bench TIMEOUT 600)
endif()
