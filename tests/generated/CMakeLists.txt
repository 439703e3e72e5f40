# Generated code (issue 5, docs/codegen.md). Label "generated".
#  - proprio_generate() at build time on small robots (data/), used by model_test;
#  - every header of the committed generated/ and of the build-time robots compiles alone with
#    -Wall -Wextra -Wpedantic -Werror (one test and translation unit per header);
#  - an unobservable sensor set is refused at compile time (unobservable_ko.cpp);
#  - the committed generated/ is current (`proprio generate --check`, tolerance in docs/codegen.md).
if(NOT TARGET proprio_cli)
  return()
endif()

proprio_generate(TARGET proprio_generated_tiny ROBOT data/tiny.yaml)
proprio_generate(TARGET proprio_generated_tiny_one_imu ROBOT data/tiny_one_imu.yaml NO_FULL ALLOW_UNOBSERVABLE)

# The estimators library (INSTANTIATE): a consumer that compiles none of the estimators it runs.
proprio_generate(TARGET proprio_generated_tiny_library ROBOT data/tiny.yaml NO_FULL
                 INSTANTIATE tip:AugmentedKalman mid:SteadyStateKalman *:StaticLeastSquares)
proprio_add_gtest(generated_estimators_library_test estimators_library_test.cpp LIBS proprio_generated_tiny_library LABELS generated)
find_program(PROPRIO_NM NAMES nm)
if(PROPRIO_NM)
  add_test(NAME generated.estimators_library_is_linked_not_compiled
    COMMAND ${CMAKE_COMMAND} -DNM=${PROPRIO_NM}
            "-DOBJECT=$<TARGET_OBJECTS:generated_estimators_library_test>"
            "-DLIBRARY=$<TARGET_FILE:proprio_generated_tiny_library_estimators>" -DCOUNT=4
            -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_instantiated_elsewhere.cmake)
  set_tests_properties(generated.estimators_library_is_linked_not_compiled PROPERTIES LABELS generated)
endif()

# `proprio estimate`'s run-time path against the library's fixed-size estimator (replay_test.cpp).
proprio_add_gtest(generated_replay_test replay_test.cpp LIBS proprio_calibration proprio_generated_tiny_library LABELS generated)
target_compile_definitions(generated_replay_test PRIVATE PROPRIO_GENERATED_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_include_directories(generated_replay_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/codegen)  # support/

proprio_add_gtest(generated_model_test model_test.cpp LIBS proprio_codegen proprio_generated_tiny LABELS generated SHARED_FIXTURE)
target_compile_definitions(generated_model_test PRIVATE PROPRIO_GENERATED_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# The committed bar and PneuNet headers (generated/): tested when present.
if(EXISTS ${PROJECT_SOURCE_DIR}/generated/proprio/robots/bar/bar.hpp AND EXISTS ${PROJECT_SOURCE_DIR}/generated/proprio/robots/pneunet/pneunet.hpp)
  target_compile_definitions(generated_model_test PRIVATE PROPRIO_HAVE_COMMITTED_ROBOTS=1)
endif()

# ---- each header alone ---------------------------------------------------------------------------
file(GLOB_RECURSE committed RELATIVE ${PROJECT_SOURCE_DIR}/generated CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/generated/proprio/robots/*.hpp)
set(tiny_headers tiny.hpp info.hpp cases.hpp mid.hpp tip.hpp full/mesh.hpp full/mid.hpp full/tip.hpp)
# One test per header (tests/online/compile_header.cmake: its own translation unit, included
# twice, -Wall -Wextra -Wpedantic -Werror, syntax only), so that ctest runs them in parallel.
# The first include directory is the header's own (its warnings fire), the others are system.
# Compiled by a user's compiler (PROPRIO_USER_CXX, tests/CMakeLists.txt), with GCC's precompiled
# Eigen when that is GCC.
set(pch "")
if(PROPRIO_GXX)
  string(REPLACE ";" "$<SEMICOLON>" pch "${PROPRIO_EIGEN_PCH_GXX_17}")
endif()
function(proprio_generated_header_test header own)
  string(MAKE_C_IDENTIFIER ${header} id)
  add_test(NAME generated.header_alone.${id}
           COMMAND ${CMAKE_COMMAND} -DCOMPILER=${PROPRIO_USER_CXX} -DSTD=17 -DHEADER=${header}
                   "-DINCLUDES=${own}$<SEMICOLON>${PROJECT_SOURCE_DIR}/include$<SEMICOLON>${PROPRIO_EIGEN_INC}"
                   -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/alone "-DPCH=${pch}"
                   -P ${PROJECT_SOURCE_DIR}/tests/online/compile_header.cmake)
  set_tests_properties(generated.header_alone.${id} PROPERTIES LABELS "generated;headers")
endfunction()
foreach(h IN LISTS committed)
  proprio_generated_header_test(${h} ${PROJECT_SOURCE_DIR}/generated)
endforeach()
foreach(h IN LISTS tiny_headers)
  proprio_generated_header_test(proprio/robots/tiny/${h} ${CMAKE_CURRENT_BINARY_DIR}/proprio_generated_tiny)
endforeach()

# ---- an unobservable sensor set does not compile ---------------------------------------------------
add_executable(generated_unobservable_ko EXCLUDE_FROM_ALL unobservable_ko.cpp)
target_link_libraries(generated_unobservable_ko PRIVATE proprio::proprio proprio_generated_tiny_one_imu)
add_test(NAME generated.unobservable_sensor_set_refused
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target generated_unobservable_ko)
set_tests_properties(generated.unobservable_sensor_set_refused PROPERTIES LABELS generated TIMEOUT 600
  PASS_REGULAR_EXPRESSION "this sensor set is marked unobservable by the generator")

# ---- the committed generated/ is current -----------------------------------------------------------
# The flags must be the ones generated/ was made with (docs/codegen.md, "Keeping generated/ current").
set(committed_flags_bar --no-full)
set(committed_flags_pneunet --no-full)
foreach(robot bar pneunet)
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/generated/proprio/robots/${robot}/${robot}.hpp)
    continue()
  endif()
  add_test(NAME generated.committed_${robot}_is_current
    COMMAND proprio_cli generate ${PROJECT_SOURCE_DIR}/examples/robots/${robot}.yaml
            --out ${PROJECT_SOURCE_DIR}/generated --check ${committed_flags_${robot}})
  # Regenerating in memory takes 3-4 s per robot since the shared-modes Ritz route (2.5 s bar,
  # 3.8 s PneuNet measured here): part of the default run.
  set_tests_properties(generated.committed_${robot}_is_current PROPERTIES LABELS generated TIMEOUT 900)
endforeach()
