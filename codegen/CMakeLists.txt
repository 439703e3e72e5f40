# The offline toolchain, one folder per module under src/: robot (robot files), mesh (gmsh,
# selections, quality), fem (assembly, loads, point location, natural modes, the sparse Cholesky
# factor), reduce (balanced reduction, errors, the reduction file), sensors (IMU plates,
# placement, IMU synthesis), simulate (full-order PMI, inputs, runs), emit (generated headers),
# io (Matrix Market, VTU, number text, progress line), linalg (the dense decompositions behind
# plain functions, instantiated once), recordings (sensor logs, markers, force logs, marker
# registration). A module's public headers are in include/proprio/codegen/ (their names as
# before), its private headers next to its sources; a private header of another module is
# included by its folder ("io/number_text.hpp"). Sources are picked up by glob (src/*/*.cpp): no
# central list to edit.
#
# The calibration modules (thesis chapter 5) are a library of their own, proprio_calibration:
# identify (material identification from markers, Ceres) and replay (a sensor log through the
# run-time-sized estimator). Only the `proprio` program and their tests link it, so the demo,
# which needs the toolchain's simulation but not its calibration, compiles neither.
find_package(CHOLMOD REQUIRED)
find_package(Gmsh REQUIRED)
find_package(Spectra REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)

set(PROPRIO_CALIBRATION_MODULES identify replay)
set(PROPRIO_CALIBRATION_MODULES ${PROPRIO_CALIBRATION_MODULES} PARENT_SCOPE)  # tests/codegen links their tests to it
file(GLOB PROPRIO_CODEGEN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
set(PROPRIO_CALIBRATION_SOURCES)
foreach(module IN LISTS PROPRIO_CALIBRATION_MODULES)
  file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/*.cpp)
  list(APPEND PROPRIO_CALIBRATION_SOURCES ${module_sources})
endforeach()
list(REMOVE_ITEM PROPRIO_CODEGEN_SOURCES ${PROPRIO_CALIBRATION_SOURCES})
add_library(proprio_codegen STATIC ${PROPRIO_CODEGEN_SOURCES})
add_library(proprio::codegen ALIAS proprio_codegen)
target_include_directories(proprio_codegen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(proprio_codegen PUBLIC cxx_std_20)
target_link_libraries(proprio_codegen
  PUBLIC proprio::proprio Eigen3::Eigen CHOLMOD::CHOLMOD nlohmann_json::nlohmann_json
  PRIVATE proprio_warnings Gmsh::Gmsh Spectra::Spectra yaml-cpp)
set_target_properties(proprio_codegen PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(proprio_calibration STATIC ${PROPRIO_CALIBRATION_SOURCES})
add_library(proprio::calibration ALIAS proprio_calibration)
target_include_directories(proprio_calibration PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(proprio_calibration PUBLIC proprio_codegen PRIVATE proprio_warnings yaml-cpp Ceres::ceres)
set_target_properties(proprio_calibration PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB PROPRIO_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(REMOVE_ITEM PROPRIO_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
if(PROPRIO_CLI_SOURCES)
  # The program is proprio::cli::run() in a library of its own, so that tests call it in-process
  # (a process start costs more than most of their cases); main.cpp only calls it.
  add_library(proprio_cli_app STATIC ${PROPRIO_CLI_SOURCES})
  target_include_directories(proprio_cli_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  target_link_libraries(proprio_cli_app PUBLIC proprio_calibration CLI11::CLI11 PRIVATE proprio_warnings)
  # CLI11 is header-only and most of each sub-command's compile time (7 of 9 s): the sub-commands
  # compile as two unity translation units, so it is parsed and instantiated twice, not 13 times.
  set_target_properties(proprio_cli_app PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
  add_executable(proprio_cli ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
  set_target_properties(proprio_cli PROPERTIES OUTPUT_NAME proprio RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_libraries(proprio_cli PRIVATE proprio_cli_app proprio_warnings)
  install(TARGETS proprio_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
