# Run at every build: writes the code version (git describe, commit, dirty flag) into a header,
# touching it only when it changed, so provenance names the code the binary was built from.
execute_process(COMMAND git describe --always --tags --dirty --abbrev=12
                WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE describe
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc1)
execute_process(COMMAND git rev-parse HEAD
                WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE commit
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc2)
if(NOT rc1 EQUAL 0)
  set(describe "unknown")
endif()
if(NOT rc2 EQUAL 0)
  set(commit "unknown")
endif()
set(dirty false)
if(describe MATCHES "-dirty$")
  set(dirty true)
endif()
set(content "#pragma once\n#define FINEFLOW_GIT_DESCRIBE \"${describe}\"\n#define FINEFLOW_GIT_COMMIT \"${commit}\"\n#define FINEFLOW_GIT_DIRTY ${dirty}\n")
if(EXISTS ${OUTPUT})
  file(READ ${OUTPUT} old)
else()
  set(old "")
endif()
if(NOT old STREQUAL content)
  file(WRITE ${OUTPUT} "${content}")
endif()
