# Google Benchmark programs; each area (bench/online, bench/codegen) owns its CMakeLists.txt.
find_package(benchmark REQUIRED)
file(GLOB PROPRIO_BENCH_AREAS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(area_file IN LISTS PROPRIO_BENCH_AREAS)
  get_filename_component(area ${area_file} DIRECTORY)
  add_subdirectory(${area})
endforeach()
