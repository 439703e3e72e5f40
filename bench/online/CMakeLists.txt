# Online step-latency benchmarks: one program per bench_online_*.cpp (names
# <Strategy>/<Fixed|Dynamic>/r:<r>/imus:<m>, counters p50_ns p99_ns p999_ns max_ns allocs_per_step).
# The library is header-only, so the flags of the program that includes it decide its speed.
# Default: the compiler's default target (x86-64 baseline, SSE2), which runs on any machine the
# binary is copied to; -DPROPRIO_BENCH_NATIVE=ON compiles these programs with -march=native
# (AVX2/FMA/AVX-512 where the build machine has them), as a real-time user building for the
# target computer would. Results for both: docs/performance.md.
option(PROPRIO_BENCH_FULL_GRID "Online benchmarks: every fixed-size grid point (long build)" OFF)
option(PROPRIO_BENCH_NATIVE "Online benchmarks: compile with -march=native" OFF)
file(GLOB PROPRIO_ONLINE_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_online_*.cpp)
foreach(src IN LISTS PROPRIO_ONLINE_BENCHES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE proprio::proprio benchmark::benchmark proprio_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/online)
  if(PROPRIO_BENCH_NATIVE)
    target_compile_options(${name} PRIVATE -march=native)
  endif()
  if(PROPRIO_BENCH_FULL_GRID)
    target_compile_definitions(${name} PRIVATE PROPRIO_BENCH_FULL_GRID)
  endif()
endforeach()
