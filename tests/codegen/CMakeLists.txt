# Offline toolchain tests: one gtest program per <module>_test.cpp, mirroring codegen/src.
# Labels: "codegen"; suites named *Long are labelled "long" (outside the default run).
file(GLOB PROPRIO_CODEGEN_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src IN LISTS PROPRIO_CODEGEN_TESTS)
  get_filename_component(name ${src} NAME_WE)
  # A calibration module's test (identify_test, replay_test) links its library.
  string(REGEX REPLACE "_test$" "" module ${name})
  if(module IN_LIST PROPRIO_CALIBRATION_MODULES)
    proprio_add_gtest(codegen_${name} ${src} LIBS proprio_calibration LABELS codegen)
  else()
    proprio_add_gtest(codegen_${name} ${src} LIBS proprio_codegen LABELS codegen)
  endif()
  target_include_directories(codegen_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(codegen_${name} PRIVATE
    PROPRIO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PROPRIO_GENERATED_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/generated/data"
    PROPRIO_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
endforeach()
