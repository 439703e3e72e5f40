# The `proprio` program end to end: JSON outputs and clear errors with non-zero exits.
if(TARGET proprio_cli)
  find_package(nlohmann_json 3 REQUIRED)
  proprio_add_gtest(cli_test cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS cli)
  target_compile_definitions(cli_test PRIVATE
    PROPRIO_CLI="$<TARGET_FILE:proprio_cli>"
    PROPRIO_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/codegen/data"
    PROPRIO_GENERATED_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/generated/data"
    PROPRIO_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  target_include_directories(cli_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/codegen)  # support/
  add_dependencies(cli_test proprio_cli)

  # `proprio generate` on hostile input (issue 24); it compiles the headers it generates.
  get_target_property(eigen_dirs Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  set(header_flags "-isystem '${PROJECT_SOURCE_DIR}/include'")
  foreach(dir IN LISTS eigen_dirs)
    string(APPEND header_flags " -isystem '${dir}'")
  endforeach()
  # The program runs in the test's process (proprio::cli::run()).
  proprio_add_gtest(cli_generate_hostile_test generate_hostile_test.cpp LIBS proprio_cli_app LABELS cli)
  target_compile_definitions(cli_generate_hostile_test PRIVATE
    PROPRIO_CXX="${CMAKE_CXX_COMPILER}" PROPRIO_HEADER_FLAGS="${header_flags}")
  target_include_directories(cli_generate_hostile_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/codegen)  # support/

  # Every sub-command on hostile input (issue 24): options, robot files, models, output folders.
  # The program runs in the test's process (proprio::cli::run()).
  proprio_add_gtest(cli_hostile_test hostile_test.cpp LIBS proprio_cli_app LABELS cli)
  target_include_directories(cli_hostile_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/codegen)  # support/
  target_compile_definitions(cli_hostile_test PRIVATE PROPRIO_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/codegen/data")
endif()

if(TARGET proprio-demo)
  # `proprio-demo --quick` (issue 6, docs/demo.md): the generated estimators against the ground truth.
  # Two runs of the program (the setup tests of one ctest fixture): the committed seeds, and the bar's studies on a
  # second seed (the PneuNet study is seed-independent in what it checks and the slower to set up);
  # then the checks on what they wrote.
  find_package(nlohmann_json 3 REQUIRED)
  set(demo_dir ${CMAKE_CURRENT_BINARY_DIR}/demo-quick)
  set(demo_seed_dir ${CMAKE_CURRENT_BINARY_DIR}/demo-quick-seed)
  add_test(NAME demo.quick_run COMMAND proprio-demo --quick --out ${demo_dir})
  set_tests_properties(demo.quick_run PROPERTIES LABELS demo TIMEOUT 600 FIXTURES_SETUP demo_quick)
  add_test(NAME demo.quick_run_second_seed COMMAND proprio-demo --quick --seed 1 --robot bar --out ${demo_seed_dir})
  set_tests_properties(demo.quick_run_second_seed PROPERTIES LABELS demo TIMEOUT 600 FIXTURES_SETUP demo_quick)
  add_executable(demo_test demo_test.cpp)
  target_link_libraries(demo_test PRIVATE GTest::gtest GTest::gtest_main proprio_warnings nlohmann_json::nlohmann_json)
  target_compile_features(demo_test PRIVATE cxx_std_17)
  target_compile_definitions(demo_test PRIVATE PROPRIO_DEMO_DIR="${demo_dir}" PROPRIO_DEMO_SEED_DIR="${demo_seed_dir}")
  add_dependencies(demo_test proprio-demo)
  gtest_discover_tests(demo_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS demo FIXTURES_REQUIRED demo_quick)
endif()
