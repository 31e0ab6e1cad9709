# Render tests: real OSMesa contexts (CPU), golden images in media/golden/.
add_executable(render_tests test_image.cpp test_canvas.cpp test_golden.cpp test_video.cpp test_sink.cpp
    test_plot.cpp)
target_link_libraries(render_tests PRIVATE test_main impulse_render impulse_run)
# The SVG test checks the written files with Python's XML parser (a real parser, not ours).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
target_compile_definitions(render_tests PRIVATE
    IMPULSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IMPULSE_BINARY_DIR="${PROJECT_BINARY_DIR}"
    IMPULSE_PYTHON="${Python3_EXECUTABLE}")
catch_discover_tests(render_tests TEST_PREFIX "render: " EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS render ENVIRONMENT "${IMPULSE_TEST_ENV}")
