# proprio_generate(TARGET <name> ROBOT <robot.yaml> [OUT <dir>] [NO_FULL] [ALLOW_UNOBSERVABLE]
#                  [LAMBDA <value>] [INSTANTIATE <case:strategy>...] [DEPENDS <files>...])
#
# Runs `proprio generate ROBOT --out OUT` at build time (docs/codegen.md) and defines an INTERFACE
# library <name> whose include path is OUT, so that
#
#   proprio_generate(TARGET my_robot ROBOT robots/my_robot.yaml)
#   target_link_libraries(my_loop PRIVATE my_robot)
#
# lets my_loop `#include "proprio/robots/<robot name>/<robot name>.hpp"`; the headers are
# regenerated when the robot file (or a file listed in DEPENDS, e.g. an STL it references)
# changes. With INSTANTIATE (e.g. `INSTANTIATE tip:AugmentedKalman`, `*:SteadyStateKalman`) the
# estimators asked for are compiled once into a static library <name>_estimators that <name>
# links: a translation unit that includes "proprio/robots/<robot>/estimators.hpp" and uses those
# estimators compiles none of them (docs/codegen.md, "Estimators library"). OUT defaults to ${CMAKE_CURRENT_BINARY_DIR}/<name>. The `proprio` program is this
# build's proprio_cli target when there is one, else the installed one next to this package
# (or PROPRIO_EXECUTABLE).
set(_PROPRIO_GENERATE_LIST_DIR "${CMAKE_CURRENT_LIST_DIR}")

function(proprio_generate)
  cmake_parse_arguments(ARG "NO_FULL;ALLOW_UNOBSERVABLE" "TARGET;ROBOT;OUT;LAMBDA" "DEPENDS;INSTANTIATE" ${ARGN})
  if(NOT ARG_TARGET OR NOT ARG_ROBOT)
    message(FATAL_ERROR "proprio_generate: TARGET and ROBOT are required")
  endif()
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "proprio_generate: unknown arguments: ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  get_filename_component(robot "${ARG_ROBOT}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  if(NOT EXISTS "${robot}")
    message(FATAL_ERROR "proprio_generate: robot file '${robot}' does not exist")
  endif()
  if(NOT ARG_OUT)
    set(ARG_OUT "${CMAKE_CURRENT_BINARY_DIR}/${ARG_TARGET}")
  endif()
  get_filename_component(out "${ARG_OUT}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_BINARY_DIR}")

  if(TARGET proprio_cli)
    set(exe "$<TARGET_FILE:proprio_cli>")
    set(exe_dep proprio_cli)
  else()
    if(NOT PROPRIO_EXECUTABLE)
      find_program(PROPRIO_EXECUTABLE proprio
        HINTS "${_PROPRIO_GENERATE_LIST_DIR}/../../../bin" "${_PROPRIO_GENERATE_LIST_DIR}/../../bin")
    endif()
    if(NOT PROPRIO_EXECUTABLE)
      message(FATAL_ERROR "proprio_generate: the `proprio` program was not found; set PROPRIO_EXECUTABLE")
    endif()
    set(exe "${PROPRIO_EXECUTABLE}")
    set(exe_dep "${PROPRIO_EXECUTABLE}")
  endif()

  set(flags "")
  if(ARG_NO_FULL)
    list(APPEND flags --no-full)
  endif()
  if(ARG_ALLOW_UNOBSERVABLE)
    list(APPEND flags --allow-unobservable)
  endif()
  if(DEFINED ARG_LAMBDA)
    list(APPEND flags --lambda ${ARG_LAMBDA})
  endif()
  # The estimators library's source has a fixed path (the headers' names depend on the robot).
  set(library_source "")
  if(ARG_INSTANTIATE)
    set(library_source "${out}/${ARG_TARGET}_estimators.cpp")
    foreach(instance IN LISTS ARG_INSTANTIATE)
      list(APPEND flags --instantiate "${instance}")
    endforeach()
    list(APPEND flags --estimators-source "${library_source}")
  endif()
  # The header names depend on the robot's contents (its name and contact cases), so the build
  # tracks a stamp file written after a successful generation.
  set(stamp "${out}/${ARG_TARGET}.stamp")
  add_custom_command(OUTPUT "${stamp}" ${library_source}
    COMMAND "${exe}" generate "${robot}" --out "${out}" ${flags}
    COMMAND "${CMAKE_COMMAND}" -E touch "${stamp}"
    DEPENDS "${robot}" ${exe_dep} ${ARG_DEPENDS}
    COMMENT "proprio generate ${ARG_ROBOT} -> ${out}"
    VERBATIM)
  add_custom_target(${ARG_TARGET}_generate DEPENDS "${stamp}")
  add_library(${ARG_TARGET} INTERFACE)
  target_include_directories(${ARG_TARGET} INTERFACE "${out}")
  if(TARGET proprio::proprio)
    target_link_libraries(${ARG_TARGET} INTERFACE proprio::proprio)
  endif()
  # CMake >= 3.19 follows an INTERFACE library's dependencies into its consumers.
  add_dependencies(${ARG_TARGET} ${ARG_TARGET}_generate)
  if(ARG_INSTANTIATE)
    add_library(${ARG_TARGET}_estimators STATIC "${library_source}")
    target_include_directories(${ARG_TARGET}_estimators PUBLIC "${out}")
    if(TARGET proprio::proprio)
      target_link_libraries(${ARG_TARGET}_estimators PUBLIC proprio::proprio)
    endif()
    add_dependencies(${ARG_TARGET}_estimators ${ARG_TARGET}_generate)
    target_link_libraries(${ARG_TARGET} INTERFACE ${ARG_TARGET}_estimators)
  endif()
endfunction()
