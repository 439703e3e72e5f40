# Offline benchmarks: one program per bench_<name>.cpp.
file(GLOB PROPRIO_CODEGEN_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS PROPRIO_CODEGEN_BENCHES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(codegen_${name} ${src})
  target_link_libraries(codegen_${name} PRIVATE proprio_codegen benchmark::benchmark proprio_warnings)
  target_compile_definitions(codegen_${name} PRIVATE PROPRIO_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
endforeach()
