# The git commit of the build, for provenance (tools/run/provenance.cpp): written at every build
# into <build>/generated/impulse_commit.h, replaced only when it changes (so nothing recompiles
# otherwise). Without git or outside a checkout (a tarball) it says "unknown"; the build never
# fails for that. Included from tools/CMakeLists.txt; run in script mode by the target below.
if(CMAKE_SCRIPT_MODE_FILE)
    set(commit "unknown")
    if(GIT_EXECUTABLE)
        execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" rev-parse HEAD
                        OUTPUT_VARIABLE head RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
        if(rc EQUAL 0 AND head MATCHES "^[0-9a-f]+$")
            set(commit "${head}")
            # Tracked files changed since that commit: the build is not that commit.
            execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" status --porcelain --untracked-files=no
                            OUTPUT_VARIABLE changes RESULT_VARIABLE rc ERROR_QUIET)
            if(rc EQUAL 0 AND NOT changes STREQUAL "")
                set(commit "${commit}-dirty")
            endif()
        endif()
    endif()
    file(WRITE "${OUTPUT}.tmp" "#define IMPULSE_COMMIT \"${commit}\"\n")
    execute_process(COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${OUTPUT}.tmp" "${OUTPUT}")
    file(REMOVE "${OUTPUT}.tmp")
    return()
endif()

find_package(Git QUIET)
set(IMPULSE_COMMIT_DIR "${CMAKE_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${IMPULSE_COMMIT_DIR}")
add_custom_target(impulse_commit
    COMMAND "${CMAKE_COMMAND}" -DGIT_EXECUTABLE=${GIT_EXECUTABLE} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -DOUTPUT=${IMPULSE_COMMIT_DIR}/impulse_commit.h -P "${CMAKE_CURRENT_LIST_FILE}"
    BYPRODUCTS "${IMPULSE_COMMIT_DIR}/impulse_commit.h"
    COMMENT "git commit for provenance")
