cmake_minimum_required(VERSION 3.20)
project(proprio VERSION 0.1.0 DESCRIPTION "Real-time shape and contact-force estimation for soft robots" LANGUAGES CXX)

# Two sides, visibly separate:
#   proprio::proprio  - INTERFACE, header-only, Eigen only: the online side (include/proprio/).
#   proprio_codegen   - the offline toolchain (codegen/): meshing, FEM, reduction, code generation,
#                       simulation. May allocate and throw.
#   proprio_calibration - on top of it, identification and replay (codegen/, thesis chapter 5);
#                       with both, the `proprio` command-line program.
# and where they meet, examples/demo/: the `proprio-demo` program, the generated robots' estimators
# against the toolchain's full-order ground truth.
option(PROPRIO_BUILD_CODEGEN "Build the offline toolchain and the proprio program" ON)
option(PROPRIO_BUILD_TESTS "Build the tests" ON)
option(PROPRIO_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(PROPRIO_BUILD_FUZZ "Build the libFuzzer targets of the offline readers (clang only; docs/fuzzing.md)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# ccache, when installed, shares compiled objects between build trees (optional).
find_program(PROPRIO_CCACHE ccache)
if(PROPRIO_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PROPRIO_CCACHE})
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(ProprioGenerate)  # proprio_generate(): generated model headers at build time (docs/codegen.md)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# ---- online side: header-only ----------------------------------------------------------------
add_library(proprio INTERFACE)
add_library(proprio::proprio ALIAS proprio)
target_include_directories(proprio INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(proprio INTERFACE Eigen3::Eigen)
target_compile_features(proprio INTERFACE cxx_std_17)

# Warnings for our own targets (not for users of the interface target).
add_library(proprio_warnings INTERFACE)
target_compile_options(proprio_warnings INTERFACE -Wall -Wextra -Wpedantic)

# ---- offline side ----------------------------------------------------------------------------
if(PROPRIO_BUILD_CODEGEN)
  add_subdirectory(codegen)
  add_subdirectory(examples/demo)
endif()

if(PROPRIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(PROPRIO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- install and package export -----------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/proprio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY generated/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(TARGETS proprio EXPORT proprioTargets)
install(EXPORT proprioTargets NAMESPACE proprio:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/proprio)
configure_package_config_file(cmake/proprioConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/proprioConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/proprio)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/proprioConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/proprioConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/proprioConfigVersion.cmake cmake/ProprioGenerate.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/proprio)
