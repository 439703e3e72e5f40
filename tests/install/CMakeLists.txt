# The exported package works for a user's project: install this build tree into a scratch prefix,
# configure a tiny consumer with find_package(proprio CONFIG REQUIRED), build it with a user's
# compiler (PROPRIO_USER_CXX, tests/CMakeLists.txt) and run it.
add_test(NAME install.consumer_project
  COMMAND ${CMAKE_COMMAND}
    -DPROPRIO_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DSCRATCH_DIR=${CMAKE_CURRENT_BINARY_DIR}/scratch
    -DCXX_COMPILER=${PROPRIO_USER_CXX}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install.consumer_project PROPERTIES LABELS install TIMEOUT 300)
