# ctest helper: compile one public header alone (its own TU) with warnings as errors.
# -DCOMPILER= -DSTD= -DHEADER=proprio/x.hpp -DINCLUDES=a;b -DWORKDIR= [-DPCH=file;flags...]
# PCH (proprio_test_pch() of <Eigen/Core>): used only when the header includes Eigen itself,
# directly or through our headers, so that Eigen coming first changes nothing it sees; a header
# without Eigen (status.hpp) is compiled without it, so a missing standard include still fails.
cmake_minimum_required(VERSION 3.20)  # script mode: IN_LIST, list(POP_FRONT)
string(REPLACE "/" "_" tu ${HEADER})
set(src ${WORKDIR}/${tu}_${STD}.cpp)
file(MAKE_DIRECTORY ${WORKDIR})
file(WRITE ${src} "#include \"${HEADER}\"\n#include \"${HEADER}\"\nint main() { return 0; }\n")
# the first include dir is ours (-I: warnings there must fire), the others (Eigen) are system
list(GET INCLUDES 0 own)
set(others ${INCLUDES})
list(REMOVE_AT others 0)
set(inc_flags)
foreach(dir IN LISTS others)
  list(APPEND inc_flags -isystem ${dir})
endforeach()

# Does HEADER reach an Eigen header through "..." includes found in INCLUDES?
set(pch_flags)
if(PCH)
  list(GET PCH 0 pch_file)
  set(pending ${HEADER})
  set(seen)
  set(uses_eigen OFF)
  while(pending AND NOT uses_eigen)
    list(POP_FRONT pending name)
    if(name IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${name})
    foreach(dir IN LISTS INCLUDES)
      if(EXISTS ${dir}/${name})
        file(STRINGS ${dir}/${name} lines REGEX "^[ \t]*#[ \t]*include")
        foreach(line IN LISTS lines)
          if(line MATCHES "<Eigen/")
            set(uses_eigen ON)
          elseif(line MATCHES "\"([^\"]+)\"")
            list(APPEND pending ${CMAKE_MATCH_1})
          endif()
        endforeach()
        break()
      endif()
    endforeach()
  endwhile()
  if(uses_eigen AND EXISTS ${pch_file})
    set(pch_flags ${PCH})
    list(REMOVE_AT pch_flags 0)
  endif()
endif()

execute_process(COMMAND ${COMPILER} -std=c++${STD} -Wall -Wextra -Wpedantic -Werror -fsyntax-only
                        ${pch_flags} -I${own} ${inc_flags} ${src}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${HEADER} does not compile alone with ${COMPILER} -std=c++${STD}:\n${out}${err}")
endif()
