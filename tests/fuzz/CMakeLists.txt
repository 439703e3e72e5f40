# libFuzzer targets of the offline readers (issue 24; docs/fuzzing.md). Only in a tree configured
# with clang and -DPROPRIO_BUILD_FUZZ=ON (libFuzzer's runtime: Debian's libclang-rt-14-dev):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DPROPRIO_BUILD_FUZZ=ON \
#         -DPROPRIO_BUILD_BENCH=OFF
# Each target compiles the readers it fuzzes from source with the fuzzer's instrumentation and
# the address and undefined-behaviour sanitizers. The bounded runs (fuzz.*, 10 s each on the
# committed seed corpus in corpus/) carry the labels fuzz and long: outside ./bootstrap test.
set(fuzz_targets robot_file stl matrix_market recordings)
if(NOT PROPRIO_BUILD_FUZZ)
  # The default tree (no libFuzzer): the committed seeds replayed through each target's entry
  # point, linked against the library (fuzz_corpus.*, seconds; docs/fuzzing.md, "In CI").
  if(TARGET proprio_codegen)
    add_executable(fuzz_corpus_replay corpus_replay.cpp)
    foreach(target IN LISTS fuzz_targets)
      add_library(fuzz_entry_${target} OBJECT ${target}_fuzz.cpp)
      target_compile_definitions(fuzz_entry_${target} PRIVATE LLVMFuzzerTestOneInput=proprio_fuzz_${target})
      target_link_libraries(fuzz_entry_${target} PRIVATE proprio_codegen proprio_warnings)
      target_link_libraries(fuzz_corpus_replay PRIVATE fuzz_entry_${target})
      add_test(NAME fuzz_corpus.${target} COMMAND fuzz_corpus_replay ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
      set_tests_properties(fuzz_corpus.${target} PROPERTIES LABELS codegen TIMEOUT 60)
    endforeach()
    target_link_libraries(fuzz_corpus_replay PRIVATE proprio_codegen proprio_warnings)
  endif()
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PROPRIO_BUILD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++); this tree uses ${CMAKE_CXX_COMPILER_ID}")
endif()
find_package(yaml-cpp REQUIRED)

set(src ${PROJECT_SOURCE_DIR}/codegen/src)
set(fuzz_sources_robot_file ${src}/robot/robot.cpp ${src}/robot/names.cpp ${src}/io/printable.cpp)
set(fuzz_sources_stl ${src}/mesh/stl_check.cpp ${src}/io/printable.cpp)
set(fuzz_sources_matrix_market ${src}/io/matrix_market.cpp ${src}/io/printable.cpp)
set(fuzz_sources_recordings ${src}/recordings/cells.cpp ${src}/recordings/csv_table.cpp ${src}/recordings/sensor_log.cpp
    ${src}/recordings/markers.cpp ${src}/recordings/force_log.cpp ${src}/io/printable.cpp)
set(PROPRIO_FUZZ_SECONDS 10 CACHE STRING "Seconds of each bounded fuzz run (ctest -L fuzz)")

foreach(target IN LISTS fuzz_targets)
  add_executable(fuzz_${target} ${target}_fuzz.cpp ${fuzz_sources_${target}})
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/codegen/include ${src})
  target_compile_features(fuzz_${target} PRIVATE cxx_std_20)
  target_compile_options(fuzz_${target} PRIVATE -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${target} PRIVATE Eigen3::Eigen yaml-cpp)
  # New inputs go to the build tree's corpus (the first folder); the committed seeds stay as they are.
  set(found ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target})
  file(MAKE_DIRECTORY ${found})
  add_test(NAME fuzz.${target}
           COMMAND fuzz_${target} -max_total_time=${PROPRIO_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
                   ${found} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS "fuzz;long" TIMEOUT 120)
endforeach()
