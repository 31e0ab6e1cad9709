# CLI tests run the real `impulse` binary.
add_executable(cli_tests test_cli.cpp)
target_link_libraries(cli_tests PRIVATE test_main)
target_compile_definitions(cli_tests PRIVATE
    IMPULSE_BIN="$<TARGET_FILE:impulse>"
    IMPULSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_tests impulse)
catch_discover_tests(cli_tests TEST_PREFIX "cli: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS cli ENVIRONMENT "${IMPULSE_TEST_ENV}")

# `impulse live` on a terminal (libedit): history, completion, Ctrl-C and Ctrl-D through a
# pseudo-terminal driven by Python's pty module.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME "cli: live on a terminal: Up recalls, Tab completes, Ctrl-C drops the line or stops the run, Ctrl-D exits 0"
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_live_prompt.py $<TARGET_FILE:impulse>)
set_tests_properties("cli: live on a terminal: Up recalls, Tab completes, Ctrl-C drops the line or stops the run, Ctrl-D exits 0"
    PROPERTIES LABELS cli TIMEOUT 180 ENVIRONMENT "${IMPULSE_TEST_ENV}")

# write_file_atomic itself (tools/run/output.h), apart from the binary: the old file survives
# each failure whole, and the final name is replaced by a rename.
add_executable(output_tests test_output.cpp)
target_link_libraries(output_tests PRIVATE test_main impulse_run)
catch_discover_tests(output_tests TEST_PREFIX "cli: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS cli ENVIRONMENT "${IMPULSE_TEST_ENV}")

# Continuing runs: run --continue of finished runs, and trajectories resumed from checkpoints,
# each against one uninterrupted run (ffprobe reads the movies).
add_executable(continue_tests test_continue.cpp)
target_link_libraries(continue_tests PRIVATE test_main)
target_compile_definitions(continue_tests PRIVATE IMPULSE_BIN="$<TARGET_FILE:impulse>")
add_dependencies(continue_tests impulse)
catch_discover_tests(continue_tests TEST_PREFIX "cli: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS cli ENVIRONMENT "${IMPULSE_TEST_ENV}")

# The plots through the binary, read back from their SVG: a sweep over two keys (one fit per
# value of the second), and the small-I region's log view in impulse.svg and the paper's fig1.
add_executable(plots_tests test_plots.cpp)
target_link_libraries(plots_tests PRIVATE test_main)
target_compile_definitions(plots_tests PRIVATE IMPULSE_BIN="$<TARGET_FILE:impulse>")
add_dependencies(plots_tests impulse)
catch_discover_tests(plots_tests TEST_PREFIX "cli: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS cli ENVIRONMENT "${IMPULSE_TEST_ENV}")
