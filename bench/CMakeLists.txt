find_package(benchmark REQUIRED)
find_package(Boost REQUIRED)
file(GLOB POLYDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(polydem_bench ${POLYDEM_BENCH_SOURCES})
target_link_libraries(polydem_bench PRIVATE polydem_core benchmark::benchmark benchmark::benchmark_main Boost::headers)
target_compile_definitions(polydem_bench PRIVATE POLYDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Per-stage profile, memory per grain and state hash of the whole-step scene.
add_executable(polydem_step_profile step_profile.cpp)
target_link_libraries(polydem_step_profile PRIVATE polydem_core)
# The paired two-thread benchmark's short size: its one- and two-thread worlds must end
# with the same bits (it reports an error otherwise).
add_test(NAME bench_two_threads_alternated COMMAND polydem_bench
  "--benchmark_filter=^BM_StepTwoThreadsAlternated/64/5/")
set_tests_properties(bench_two_threads_alternated PROPERTIES LABELS fast TIMEOUT 300
  PASS_REGULAR_EXPRESSION "rounds=4 .*hash=[0-9a-f]+" FAIL_REGULAR_EXPRESSION "ERROR OCCURRED"
  SKIP_REGULAR_EXPRESSION "needs two allowed CPUs")
# The step-against-clip script (docs/performance.md, "The step against the clip") runs on
# the built benchmark, one short run; and it names the option of a bad argument.
if(EXISTS /usr/bin/python3)
  add_test(NAME bench_step_against_clip COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/step_against_clip.py
    --bench $<TARGET_FILE:polydem_bench> --runs 1 --sides 20)
  set_tests_properties(bench_step_against_clip PROPERTIES LABELS fast TIMEOUT 300
    PASS_REGULAR_EXPRESSION "\\| BM_Step/20/1 \\(400 grains\\) \\| [0-9.]+-[0-9.]+ \\| [0-9.]+; ")
  add_test(NAME bench_step_against_clip_bad_sides COMMAND /usr/bin/python3
    ${CMAKE_CURRENT_SOURCE_DIR}/step_against_clip.py --bench $<TARGET_FILE:polydem_bench> --sides 30)
  set_tests_properties(bench_step_against_clip_bad_sides PROPERTIES LABELS fast
    PASS_REGULAR_EXPRESSION "--sides: no target for BM_Step/30")
endif()
