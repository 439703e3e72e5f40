# proprio-demo: the end-to-end demo (docs/demo.md), a program of its own. It runs the committed
# generated robots (generated/, through proprio::proprio) against the offline toolchain's ground
# truth, so the `proprio` tool itself compiles no generated header. Sources by glob, as in codegen/.
find_package(CLI11 REQUIRED)
file(GLOB PROPRIO_DEMO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(proprio-demo ${PROPRIO_DEMO_SOURCES})
set_target_properties(proprio-demo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(proprio-demo PRIVATE proprio_codegen proprio::proprio proprio_warnings CLI11::CLI11)
target_compile_definitions(proprio-demo PRIVATE PROPRIO_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/examples/robots")
# The test build runs the demo only for its quick run's bounds, not for its latencies: -O1 there
# compiles the generated estimators it instantiates at a fraction of -O3's time, as the tests do
# (tests/CMakeLists.txt). `./bootstrap demo` and `bench` build it at full optimisation.
option(PROPRIO_DEMO_FAST_COMPILE "Compile proprio-demo at -O1 (the test build)" OFF)
if(PROPRIO_DEMO_FAST_COMPILE)
  target_compile_options(proprio-demo PRIVATE -O1)
endif()
install(TARGETS proprio-demo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
