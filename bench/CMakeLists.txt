find_package(benchmark REQUIRED)
find_package(Boost REQUIRED)
file(GLOB POLYDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(polydem_bench ${POLYDEM_BENCH_SOURCES})
target_link_libraries(polydem_bench PRIVATE polydem_core benchmark::benchmark benchmark::benchmark_main Boost::headers)
target_compile_definitions(polydem_bench PRIVATE POLYDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Per-stage profile, memory per grain and state hash of the whole-step scene.
add_executable(polydem_step_profile step_profile.cpp)
target_link_libraries(polydem_step_profile PRIVATE polydem_core)
