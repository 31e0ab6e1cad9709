find_package(CLI11 REQUIRED)

# The plots built from results: a library so the golden-image tests draw exactly what impulse does.
add_library(impulse_figures figures.cpp)
target_include_directories(impulse_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(impulse_figures PUBLIC impulse_engine impulse_render)

add_executable(impulse main.cpp cmd_diff.cpp cmd_run.cpp cmd_bench.cpp cmd_bench_render.cpp cmd_bench_memory.cpp cmd_bench_accuracy.cpp cmd_bench_convergence.cpp bench_measure.cpp cmd_model.cpp cmd_sweep.cpp cmd_paper.cpp cmd_paper_study.cpp cmd_paper_choices.cpp cmd_live.cpp live_server.cpp sweep.cpp results_io.cpp scene_file.cpp simulate.cpp run_state.cpp output.cpp interrupt.cpp trajectory.cpp)
target_link_libraries(impulse PRIVATE impulse_engine impulse_render impulse_figures CLI11::CLI11)
target_compile_definitions(impulse PRIVATE IMPULSE_VERSION="${PROJECT_VERSION}")
# The browser view's HTTP server: Debian's cpp-httplib (a compiled library there, with its flags).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(impulse PRIVATE PkgConfig::HTTPLIB)
# Its JSON API is read by Debian's nlohmann-json (header-only): strict RFC 8259.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(impulse PRIVATE nlohmann_json::nlohmann_json)
