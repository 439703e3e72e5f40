# Offline toolchain tests: one gtest program per <module>_test.cpp, mirroring codegen/src.
# Labels: "codegen"; suites named *Long are labelled "long" (outside the default run).
file(GLOB PROPRIO_CODEGEN_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# Programs whose tests share a generated robot built once per process (proprio_add_gtest).
set(PROPRIO_SHARED_FIXTURE_TESTS emit_test replay_test)
foreach(src IN LISTS PROPRIO_CODEGEN_TESTS)
  get_filename_component(name ${src} NAME_WE)
  # A calibration module's test (identify_test, replay_test) links its library.
  string(REGEX REPLACE "_test$" "" module ${name})
  set(lib proprio_codegen)
  if(module IN_LIST PROPRIO_CALIBRATION_MODULES)
    set(lib proprio_calibration)
  endif()
  set(shared "")
  if(name IN_LIST PROPRIO_SHARED_FIXTURE_TESTS)
    set(shared SHARED_FIXTURE)
  endif()
  proprio_add_gtest(codegen_${name} ${src} LIBS ${lib} LABELS codegen ${shared})
  target_include_directories(codegen_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(codegen_${name} PRIVATE
    PROPRIO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    PROPRIO_GENERATED_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/generated/data"
    PROPRIO_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
endforeach()
