# cmake -DSOURCE=<project source> -P expect_bad.cmake
# The include check run on a fixture tree that breaks the layering at known lines: it must fail
# and name each offending include as file:line, and nothing else.
execute_process(
    COMMAND ${CMAKE_COMMAND} -DROOT=${SOURCE}/tests/design/fixture -P ${SOURCE}/cmake/check_includes.cmake
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(text "${out}${err}")
if(rc EQUAL 0)
    message(FATAL_ERROR "the include check passed a tree with bad includes:\n${text}")
endif()
foreach(expected
        "engine/bad.h:5: #include <CLI/CLI.hpp>"
        "engine/bad.h:6: #include \"run/simulate.h\""
        "render/bad.cpp:6: #include <nlohmann/json.hpp>"
        "render/bad.cpp:7: #include \"live/live_session.h\""
        "check_includes: 4 include(s) break the layering")
    string(FIND "${text}" "${expected}" at)
    if(at EQUAL -1)
        message(FATAL_ERROR "the include check did not report '${expected}':\n${text}")
    endif()
endforeach()
message(STATUS "the include check reports the fixture's 4 bad includes")
