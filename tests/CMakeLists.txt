# Tests mirror the tree: tests/online/* for include/proprio, tests/codegen/* for codegen/,
# tests/compile_fail for configuration checks, tests/install for the exported package.
# Each area owns its CMakeLists.txt; this file only discovers them.
find_package(GTest REQUIRED)
include(GoogleTest)

# proprio_add_gtest(NAME src... [LIBS libs...] [LABELS labels...])
function(proprio_add_gtest name)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main proprio_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE PROPRIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # A test program's own code is checked, not timed (speed is measured in bench/ at full
  # optimisation): -O1 instantiates the estimators it builds at a fraction of -O3's compile
  # time. The libraries it tests (proprio_codegen, a generated estimators library) keep theirs.
  target_compile_options(${name} PRIVATE -O1)
  # A test suite whose name ends in "Long" (TEST(SoakLong, ...)) is labelled "long", outside the
  # default run (ctest -LE long); the program's other tests carry LABELS.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Long.*" PROPERTIES LABELS "${ARG_LABELS}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "*Long.*" PROPERTIES LABELS long)
endfunction()

file(GLOB PROPRIO_TEST_AREAS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(area_file IN LISTS PROPRIO_TEST_AREAS)
  get_filename_component(area ${area_file} DIRECTORY)
  add_subdirectory(${area})
endforeach()
