# CLI tests run the real `impulse` binary.
add_executable(cli_tests test_cli.cpp)
target_link_libraries(cli_tests PRIVATE test_main)
target_compile_definitions(cli_tests PRIVATE
    IMPULSE_BIN="$<TARGET_FILE:impulse>"
    IMPULSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_tests impulse)
catch_discover_tests(cli_tests TEST_PREFIX "cli: " EXTRA_ARGS --warn NoTests PROPERTIES LABELS cli ENVIRONMENT "${IMPULSE_TEST_ENV}")
