# ctest helper: compile SRC; with EXPECT set, the compile must FAIL and its diagnostics must match
# the regular expression EXPECT; without, it must succeed.
# -DCOMPILER= -DSRC= -DINCLUDES=a;b -DKO=ON|OFF -DEXPECT=regex [-DPCH=file;flags...]
# PCH: proprio_test_pch() of the estimators and test models, used when it was built.
set(flags -std=c++17 -fsyntax-only -Wall -Wextra -Wpedantic)
if(PCH)
  list(GET PCH 0 pch_file)
  if(EXISTS ${pch_file})
    list(REMOVE_AT PCH 0)
    list(APPEND flags ${PCH})
  endif()
endif()
foreach(dir IN LISTS INCLUDES)
  list(APPEND flags -I${dir})
endforeach()
if(KO)
  # -Wfatal-errors: the readable message must be the FIRST error (a user reads from the top), and
  # the compiler stops there instead of instantiating the rest of the estimator (most of the time).
  list(APPEND flags -DPROPRIO_KO -Wfatal-errors)
endif()
execute_process(COMMAND ${COMPILER} ${flags} ${SRC} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(KO)
  if(rc EQUAL 0)
    message(FATAL_ERROR "${SRC} (_ko) compiled, but must be refused with: ${EXPECT}")
  endif()
  if(NOT "${out}${err}" MATCHES "${EXPECT}")
    message(FATAL_ERROR "${SRC} (_ko) failed without the expected message '${EXPECT}':\n${out}${err}")
  endif()
else()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${SRC} (_ok) must compile:\n${out}${err}")
  endif()
endif()
