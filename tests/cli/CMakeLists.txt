# The `proprio` program end to end: JSON outputs and clear errors with non-zero exits.
if(TARGET proprio_cli)
  find_package(nlohmann_json 3 REQUIRED)
  proprio_add_gtest(cli_test cli_test.cpp LIBS nlohmann_json::nlohmann_json LABELS cli)
  target_compile_definitions(cli_test PRIVATE
    PROPRIO_CLI="$<TARGET_FILE:proprio_cli>"
    PROPRIO_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/codegen/data"
    PROPRIO_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
  add_dependencies(cli_test proprio_cli)
endif()
