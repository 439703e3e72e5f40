# ctest helper: compile one public header alone (its own TU) with warnings as errors.
# -DCOMPILER= -DSTD= -DHEADER=proprio/x.hpp -DINCLUDES=a;b -DWORKDIR=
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
execute_process(COMMAND ${COMPILER} -std=c++${STD} -Wall -Wextra -Wpedantic -Werror -fsyntax-only
                        -I${own} ${inc_flags} ${src}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${HEADER} does not compile alone with ${COMPILER} -std=c++${STD}:\n${out}${err}")
endif()
