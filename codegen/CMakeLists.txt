# The offline toolchain. Sources are picked up by glob so that each module (robot, mesh, fem,
# simulate, reduce, sensors, emit) is one header in include/proprio/codegen/ and one or more
# .cpp files in src/, with no central list to edit.
find_package(CHOLMOD REQUIRED)
find_package(Gmsh REQUIRED)
find_package(Spectra REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

file(GLOB PROPRIO_CODEGEN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(proprio_codegen STATIC ${PROPRIO_CODEGEN_SOURCES})
add_library(proprio::codegen ALIAS proprio_codegen)
target_include_directories(proprio_codegen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(proprio_codegen PUBLIC cxx_std_20)
target_link_libraries(proprio_codegen
  PUBLIC proprio::proprio Eigen3::Eigen CHOLMOD::CHOLMOD nlohmann_json::nlohmann_json
  PRIVATE proprio_warnings Gmsh::Gmsh Spectra::Spectra yaml-cpp)
set_target_properties(proprio_codegen PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB PROPRIO_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
if(PROPRIO_CLI_SOURCES)
  add_executable(proprio_cli ${PROPRIO_CLI_SOURCES})
  set_target_properties(proprio_cli PROPERTIES OUTPUT_NAME proprio RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_libraries(proprio_cli PRIVATE proprio_codegen proprio_warnings CLI11::CLI11)
  install(TARGETS proprio_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
