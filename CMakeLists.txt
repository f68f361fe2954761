cmake_minimum_required(VERSION 3.25)
project(polydem VERSION 0.1.0 LANGUAGES CXX)

# Two-dimensional DEM of convex polygons after Alonso-Marroquin, Herrmann & Luding,
# "Analysis of the elasto-plastic response of a polygonal packing".

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(POLYDEM_OPENMP "Use OpenMP threads inside one simulation" ON)
option(POLYDEM_MPI "Build MPI support for sweeps" ON)
option(POLYDEM_TESTS "Build tests" ON)
option(POLYDEM_BENCH "Build benchmarks" ON)
option(POLYDEM_SANITIZE "Build with ASan+UBSan" OFF)
option(POLYDEM_FUZZ "Build libFuzzer harnesses (clang)" OFF)

# Determinism: no fused multiply-add contraction, no fast-math; results must not depend
# on what the compiler decides to fuse (practices.md, "Determinism by construction").
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra)
if(POLYDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(POLYDEM_FUZZ)
  # Every object (library included) gets ASan+UBSan and libFuzzer coverage instrumentation;
  # only the harnesses in fuzz/ link the libFuzzer driver (-fsanitize=fuzzer).
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "POLYDEM_FUZZ needs clang (CXX=clang++-14)")
  endif()
  add_compile_options(-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
if(POLYDEM_OPENMP)
  find_package(OpenMP REQUIRED)
endif()
if(POLYDEM_MPI)
  find_package(MPI COMPONENTS CXX)
endif()

# Version string recorded in every output: regenerated at every build (not only at
# configure time), see cmake/git_version.cmake.
set(POLYDEM_VERSION_HPP ${CMAKE_CURRENT_BINARY_DIR}/generated/polydem/version.hpp)
set(POLYDEM_VERSION_ARGS -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${POLYDEM_VERSION_HPP} -DPROJECT_VERSION=${PROJECT_VERSION})
execute_process(COMMAND ${CMAKE_COMMAND} ${POLYDEM_VERSION_ARGS} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/git_version.cmake)
add_custom_target(polydem_version
  COMMAND ${CMAKE_COMMAND} ${POLYDEM_VERSION_ARGS} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/git_version.cmake
  BYPRODUCTS ${POLYDEM_VERSION_HPP}
  COMMENT "Version string (git describe)"
  VERBATIM)

# One concept per file: every src/*.cpp belongs to the library.
file(GLOB POLYDEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(polydem_core STATIC ${POLYDEM_SOURCES})
add_library(polydem::polydem ALIAS polydem_core)
add_dependencies(polydem_core polydem_version)
set_target_properties(polydem_core PROPERTIES OUTPUT_NAME polydem EXPORT_NAME polydem POSITION_INDEPENDENT_CODE ON)
target_include_directories(polydem_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(polydem_core PUBLIC fmt::fmt PRIVATE nlohmann_json::nlohmann_json)
# Eigen: dense least squares of the constitutive analysis (src/envelope.cpp, src/yield_detector.cpp).
target_link_libraries(polydem_core PRIVATE Eigen3::Eigen)
if(TARGET tomlplusplus::tomlplusplus)
  target_link_libraries(polydem_core PRIVATE tomlplusplus::tomlplusplus)
endif()
if(POLYDEM_OPENMP)
  target_link_libraries(polydem_core PUBLIC OpenMP::OpenMP_CXX)
  target_compile_definitions(polydem_core PUBLIC POLYDEM_HAVE_OPENMP=1)
endif()

file(GLOB POLYDEM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cpp)
add_executable(polydem ${POLYDEM_APP_SOURCES})
target_link_libraries(polydem PRIVATE polydem_core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(polydem PRIVATE POLYDEM_PYTHON_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python"
  POLYDEM_INSTALL_PYTHON_DIR="${CMAKE_INSTALL_PREFIX}/share/polydem")
install(FILES python/polydem_plot.py DESTINATION share/polydem)
if(POLYDEM_MPI AND MPI_CXX_FOUND)
  target_link_libraries(polydem PRIVATE MPI::MPI_CXX)
  target_compile_definitions(polydem PRIVATE POLYDEM_HAVE_MPI=1)
endif()

if(POLYDEM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(POLYDEM_BENCH)
  add_subdirectory(bench)
endif()
if(POLYDEM_FUZZ)
  add_subdirectory(fuzz)
endif()

# Installed library + headers + CMake package: find_package(polydem) in another project.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS polydem_core EXPORT polydemTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS polydem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/polydem DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/polydem/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/polydem)
install(EXPORT polydemTargets NAMESPACE polydem:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/polydem)
configure_package_config_file(cmake/polydemConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/polydemConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/polydem)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/polydemConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/polydemConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/polydemConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/polydem)
