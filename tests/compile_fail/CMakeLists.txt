# Compile-time checked configuration (issue 4): each <case>.cpp is built twice under ctest, as
# <case>_ok (must compile) and <case>_ko (-DPROPRIO_KO: must fail with the expected message).
get_target_property(PROPRIO_CF_EIGEN Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
set(PROPRIO_CF_INCLUDES ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/tests/online ${PROPRIO_CF_EIGEN})
string(REPLACE ";" "$<SEMICOLON>" PROPRIO_CF_INCLUDES_ARG "${PROPRIO_CF_INCLUDES}")
# The estimators and the test models, precompiled once (tests/CMakeLists.txt): each case then
# compiles only its own configuration. What a case checks is its first diagnostic, which headers
# parsed ahead of it do not change.
proprio_test_pch(PROPRIO_CF_PCH NAME compile_fail COMPILER ${PROPRIO_USER_CXX} STD 17
                 INCLUDES ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/tests/online SYSTEM_INCLUDES ${PROPRIO_CF_EIGEN}
                 HEADERS \"proprio/proprio.hpp\" \"models/oscillator.hpp\" \"models/synthetic.hpp\")
string(REPLACE ";" "$<SEMICOLON>" PROPRIO_CF_PCH_ARG "${PROPRIO_CF_PCH}")

# case -> expected diagnostic (a regular expression on the compiler's output)
set(PROPRIO_CF_CASES
  "sensors_for_another_model|this sensor set was made for another model"
  "mismatched_sizes|size mismatch: Sensors::HU1\\(\\) must return Eigen::Matrix<double, 6\\*imus, Model::r>"
  "pressure_inputs_mismatch|size mismatch: the sensor set's pressure inputs"
  "noise_wrong_size|noise of the wrong size: R must be ny x ny"
  "actuation_without_chambers|actuation given to a model without pressure chambers"
  "static_strategy_with_chambers|StaticLeastSquares is quasi-static without actuation"
  "unobservable_sensor_set|this sensor set is marked unobservable by the generator"
  "not_a_model|Model::A1\\(\\) must return Eigen::Matrix<double, 2r, 2r>"
  "static_response_wrong_size|size mismatch: Sensors::static_response\\(\\) must return Eigen::Matrix<double, 6\\*imus, Model::q>"
  "moving_contact_with_chambers|MovingContactEstimator does not support pressure chambers yet"
  "moving_contact_without_sensor_list|MovingContactEstimator needs a cases type with")

foreach(entry IN LISTS PROPRIO_CF_CASES)
  string(FIND "${entry}" "|" bar)
  string(SUBSTRING "${entry}" 0 ${bar} case)
  math(EXPR start "${bar} + 1")
  string(SUBSTRING "${entry}" ${start} -1 expect)
  foreach(variant ok ko)
    if(variant STREQUAL "ko")
      set(ko ON)
    else()
      set(ko OFF)
    endif()
    add_test(NAME compile_fail_${case}_${variant}
             COMMAND ${CMAKE_COMMAND} -DCOMPILER=${PROPRIO_USER_CXX}
                     -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/${case}.cpp
                     -DINCLUDES=${PROPRIO_CF_INCLUDES_ARG} -DKO=${ko} "-DEXPECT=${expect}" "-DPCH=${PROPRIO_CF_PCH_ARG}"
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_compile.cmake)
    set_tests_properties(compile_fail_${case}_${variant} PROPERTIES LABELS "compile_fail")
  endforeach()
endforeach()
