# Tests mirror the tree: tests/online/* for include/proprio, tests/codegen/* for codegen/,
# tests/compile_fail for configuration checks, tests/install for the exported package.
# Each area owns its CMakeLists.txt; this file only discovers them.
find_package(GTest REQUIRED)
include(GoogleTest)

# proprio_add_gtest(NAME src... [LIBS libs...] [LABELS labels...] [SHARED_FIXTURE])
# SHARED_FIXTURE: the program's tests share a fixture built once per process (a generated robot,
# seconds to build), so the program runs as one test instead of one process per test case, each
# building the fixture again; gtest's output names a failing case.
function(proprio_add_gtest name)
  cmake_parse_arguments(ARG "SHARED_FIXTURE" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main proprio_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE PROPRIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The online headers' own standard, not the compiler's default (Clang 14's is C++14).
  target_compile_features(${name} PRIVATE cxx_std_17)
  # A test program's own code is checked, not timed (speed is measured in bench/ at full
  # optimisation): -O1 instantiates the estimators it builds at a fraction of -O3's compile
  # time. The libraries it tests (proprio_codegen, a generated estimators library) keep theirs.
  target_compile_options(${name} PRIVATE -O1)
  # A test suite whose name ends in "Long" (TEST(SoakLong, ...)) is labelled "long", outside the
  # default run (ctest -LE long); the program's other tests carry LABELS.
  if(ARG_SHARED_FIXTURE)
    add_test(NAME ${name} COMMAND ${name} --gtest_filter=-*Long.* --gtest_brief=1)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-*Long.*" PROPERTIES LABELS "${ARG_LABELS}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "*Long.*" PROPERTIES LABELS long)
endfunction()

# proprio_test_pch(OUT_VAR NAME name COMPILER path STD n [INCLUDES dirs...] [SYSTEM_INCLUDES dirs...]
#                  HEADERS <a.hpp> "b.hpp"...)
# A precompiled header of HEADERS for the tests that compile a translation unit with COMPILER
# -std=c++STD -fsyntax-only (a header alone, a compile-fail case): built once with the tests, so
# that each of them does not parse Eigen (or the estimator) anew. OUT_VAR becomes a list
# "<file>;<flags...>": the precompiled file, which the test checks exists (a tree where it was not
# built compiles without it), and the flags that include it first.
function(proprio_test_pch out_var)
  cmake_parse_arguments(ARG "" "NAME;COMPILER;STD" "INCLUDES;SYSTEM_INCLUDES;HEADERS" ${ARGN})
  if(NOT ARG_COMPILER)
    return()
  endif()
  get_filename_component(cname ${ARG_COMPILER} NAME)
  string(MAKE_C_IDENTIFIER "${ARG_NAME}_${cname}_cxx${ARG_STD}" id)
  set(stem ${PROJECT_BINARY_DIR}/tests/pch/${id}/pch.hpp)
  set(content "")
  foreach(h IN LISTS ARG_HEADERS)
    string(APPEND content "#include ${h}\n")
  endforeach()
  file(CONFIGURE OUTPUT ${stem} CONTENT "${content}")
  set(flags -std=c++${ARG_STD} -Wall -Wextra -Wpedantic -Werror)
  foreach(dir IN LISTS ARG_INCLUDES)
    list(APPEND flags -I${dir})
  endforeach()
  foreach(dir IN LISTS ARG_SYSTEM_INCLUDES)
    list(APPEND flags -isystem ${dir})
  endforeach()
  if(cname MATCHES "clang")
    set(pch ${stem}.pch)
    set(use -include-pch ${pch})
  else()
    set(pch ${stem}.gch)  # GCC takes <stem>.gch for `-include <stem>`
    set(use -include ${stem})
  endif()
  add_custom_command(OUTPUT ${pch}
    COMMAND ${ARG_COMPILER} ${flags} -x c++-header ${stem} -o ${pch} -MD -MF ${pch}.d
    DEPFILE ${pch}.d DEPENDS ${stem} COMMENT "Precompiling the ${ARG_NAME} header for ${cname} C++${ARG_STD}" VERBATIM)
  add_custom_target(pch_${id} ALL DEPENDS ${pch})
  set(${out_var} ${pch} ${use} PARENT_SCOPE)
endfunction()

# The compilers of the compile-only tests (online/, generated/) and their precompiled Eigen.
get_target_property(PROPRIO_EIGEN_INC Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
find_program(PROPRIO_GXX NAMES g++ g++-12)
find_program(PROPRIO_CLANGXX NAMES clang++ clang++-14)
# PROPRIO_USER_CXX: GCC, the compiler a Debian user's project gets by default, whatever compiler
# builds this tree (./bootstrap takes Clang, docs/performance.md "Build and compile time"); it
# compiles the generated headers alone, the compile-fail cases and the installed package's consumer.
set(PROPRIO_USER_CXX ${CMAKE_CXX_COMPILER})
if(PROPRIO_GXX)
  set(PROPRIO_USER_CXX ${PROPRIO_GXX})
endif()
proprio_test_pch(PROPRIO_EIGEN_PCH_GXX_17 NAME eigen_core COMPILER "${PROPRIO_GXX}" STD 17
                 SYSTEM_INCLUDES ${PROPRIO_EIGEN_INC} HEADERS <Eigen/Core>)
proprio_test_pch(PROPRIO_EIGEN_PCH_CLANGXX_20 NAME eigen_core COMPILER "${PROPRIO_CLANGXX}" STD 20
                 SYSTEM_INCLUDES ${PROPRIO_EIGEN_INC} HEADERS <Eigen/Core>)

file(GLOB PROPRIO_TEST_AREAS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(area_file IN LISTS PROPRIO_TEST_AREAS)
  get_filename_component(area ${area_file} DIRECTORY)
  add_subdirectory(${area})
endforeach()
