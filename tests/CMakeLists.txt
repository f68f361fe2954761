find_package(GTest REQUIRED)
# Fast tier: every tests/test_*.cpp, one binary, discovered by ctest.
file(GLOB POLYDEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(polydem_tests ${POLYDEM_TEST_SOURCES})
target_link_libraries(polydem_tests PRIVATE polydem_core GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(polydem_tests PRIVATE
  POLYDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" POLYDEM_BINARY_DIR="${PROJECT_BINARY_DIR}")
include(GoogleTest)
gtest_discover_tests(polydem_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast)
# The CLI tests of test_scene.cpp run the built program.
add_dependencies(polydem_tests polydem)

# The installed package is usable from another CMake project (not in sanitizer builds:
# the consumer is built without the sanitizer runtime).
if(NOT POLYDEM_SANITIZE)
  add_test(NAME install_find_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_find_package PROPERTIES LABELS fast)
endif()

# Tiers of long tests, one binary each, run by label (docs/testing.md): every
# tests/DIR/test_*.cpp. The fast glob above is not recursive, so they stay out of "fast".
function(polydem_test_tier binary dir label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.cpp)
  if(sources)
    add_executable(${binary} ${sources})
    target_link_libraries(${binary} PRIVATE polydem_core GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
    target_compile_definitions(${binary} PRIVATE
      POLYDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" POLYDEM_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${binary} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label} TIMEOUT 1800)
    add_dependencies(${binary} polydem)
  endif()
endfunction()
# Slow tier: long physics regressions. Soak tier: endurance runs of >= 10^6 steps
# (docs/testing.md "Soak tier").
polydem_test_tier(polydem_slow_tests slow slow)
polydem_test_tier(polydem_soak_tests soak soak)

# MPI sweep: mpirun -n 2 polydem sweep == serial (tests/mpi_sweep.sh), only when polydem is
# built with MPI and mpirun exists (without MPI every rank runs every unit: the test fails).
find_program(MPIRUN mpirun)
if(MPIRUN AND POLYDEM_MPI AND MPI_CXX_FOUND)
  add_test(NAME sweep_mpi COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mpi_sweep.sh ${MPIRUN} $<TARGET_FILE:polydem>
    ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test_sweep_tmp/mpi)
  set_tests_properties(sweep_mpi PROPERTIES LABELS fast TIMEOUT 300)
endif()

# No fused multiply-add instruction in the library's code (tests/no_fma.sh): the bits of
# every SIMD path rest on it. x86-64 only (the mnemonics it knows).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_OBJDUMP)
  add_test(NAME library_has_no_fused_multiply_add
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/no_fma.sh ${CMAKE_OBJDUMP} $<TARGET_FILE:polydem_core>)
  set_tests_properties(library_has_no_fused_multiply_add PROPERTIES LABELS fast)
endif()
