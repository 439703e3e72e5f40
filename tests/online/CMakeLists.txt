# Online (header-only) tests: one gtest program per *_test.cpp; suites named *Long are labelled
# "long" (outside the default run, tests/CMakeLists.txt). Test model types live in models/.
# The test models' numerical helpers (models/models.cpp), compiled once for every test that
# includes models/*.hpp (the benchmarks compile models.cpp into each program, with its flags).
add_library(proprio_test_models STATIC models/models.cpp)
target_include_directories(proprio_test_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(proprio_test_models PUBLIC proprio::proprio PRIVATE proprio_warnings)

file(GLOB PROPRIO_ONLINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src IN LISTS PROPRIO_ONLINE_TESTS)
  get_filename_component(name ${src} NAME_WE)
  proprio_add_gtest(online_${name} ${src} LIBS proprio::proprio proprio_test_models LABELS online)
endforeach()
# The allocation tests (alloc_guard.hpp) also run Eigen's own guard: any heap allocation inside
# Eigen while set_is_malloc_allowed(false) is in force aborts the test. Two programs, not one: GCC's
# time per translation unit grows faster than the estimators it instantiates.
target_compile_definitions(online_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_definitions(online_alloc_banks_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)

# Every public header compiles alone in its own translation unit, -Wall -Wextra -Wpedantic
# -Werror, under GCC (as C++17) and Clang (as C++20, which also takes the concepts branch);
# the umbrella header additionally under GCC C++20 and Clang C++17, so both compilers see both
# standards. Syntax-only: the point is self-containment and warnings, not code generation.
# Eigen comes precompiled for the two combinations every header is compiled in (tests/CMakeLists.txt,
# proprio_test_pch()).
file(GLOB_RECURSE PROPRIO_ONLINE_HEADERS RELATIVE ${PROJECT_SOURCE_DIR}/include CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/proprio/*.hpp)
function(proprio_header_test compiler std header pch)
  if(NOT compiler)
    return()
  endif()
  get_filename_component(cname ${compiler} NAME)
  string(REPLACE "/" "_" hname ${header})
  string(REPLACE ".hpp" "" hname ${hname})
  set(test online_header_${hname}_${cname}_cxx${std})
  string(REPLACE ";" "$<SEMICOLON>" pch "${pch}")
  add_test(NAME ${test}
           COMMAND ${CMAKE_COMMAND} -DCOMPILER=${compiler} -DSTD=${std} -DHEADER=${header}
                   -DINCLUDES=${PROJECT_SOURCE_DIR}/include$<SEMICOLON>${PROPRIO_EIGEN_INC}
                   -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/header_tu "-DPCH=${pch}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compile_header.cmake)
  set_tests_properties(${test} PROPERTIES LABELS "online;headers")
endfunction()
foreach(header IN LISTS PROPRIO_ONLINE_HEADERS)
  proprio_header_test("${PROPRIO_GXX}" 17 ${header} "${PROPRIO_EIGEN_PCH_GXX_17}")
  proprio_header_test("${PROPRIO_CLANGXX}" 20 ${header} "${PROPRIO_EIGEN_PCH_CLANGXX_20}")
endforeach()
proprio_header_test("${PROPRIO_GXX}" 20 proprio/proprio.hpp "")
proprio_header_test("${PROPRIO_CLANGXX}" 17 proprio/proprio.hpp "")
