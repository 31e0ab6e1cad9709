# The application layer: everything above the engine and the renderer, one folder per role.
# Each role is a library, so what a folder may use is written here and checked by the linker:
#   analysis/ post-processing of results the engine does not see (the paper's P(I) model, the
#           P(v) fit): engine's result structs only
#   run/    one run and its outputs (pipeline, summary, plots, checkpoints, sweeps): engine, render,
#           analysis
#   live/   the interactive session and its web server and page: run
#   paper/  the paper's plan, figures and report (`impulse paper`): run, bench (seed statistics)
#   bench/  the measured tables (`impulse bench`): run
#   cli/    main() and the thin subcommands that parse options and call the parts above
# The shell scripts (setup, demo, test, fuzz, benchmarks, Slurm) stay in tools/ itself.
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib (a compiled library there, with its flags) serves the browser view.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Debian's nlohmann-json (header-only): strict RFC 8259 for every JSON written or read (summaries,
# sweep plans, model.json, the live API).
find_package(nlohmann_json 3 REQUIRED)

add_library(impulse_analysis STATIC analysis/model.cpp analysis/speed_fit.cpp)
target_include_directories(impulse_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(impulse_analysis PUBLIC impulse_engine)

add_library(impulse_run STATIC
    run/simulate.cpp run/run_state.cpp run/output.cpp run/results_io.cpp run/trajectory.cpp
    run/sweep.cpp run/scene_file.cpp run/interrupt.cpp run/figures.cpp run/provenance.cpp
    run/stage.cpp run/stage_measure.cpp run/stage_frames.cpp
    run/stage_trajectory_vtp.cpp)
target_include_directories(impulse_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(impulse_run PUBLIC impulse_engine impulse_render impulse_analysis CLI11::CLI11 nlohmann_json::nlohmann_json)
include(${PROJECT_SOURCE_DIR}/cmake/commit.cmake)  # the commit for provenance
add_dependencies(impulse_run impulse_commit)
target_include_directories(impulse_run PRIVATE ${IMPULSE_COMMIT_DIR})
# Debian's toml++ (a shared library there; its CMake config adds TOML_HEADER_ONLY=0): scene files.
find_package(tomlplusplus 3 REQUIRED)
target_link_libraries(impulse_run PRIVATE tomlplusplus::tomlplusplus)

add_library(impulse_live STATIC live/live_server.cpp live/prompt.cpp)
target_link_libraries(impulse_live PUBLIC impulse_run PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
# Debian's libedit (BSD licence, readline-compatible API): the live prompt on a terminal.
pkg_check_modules(LIBEDIT REQUIRED IMPORTED_TARGET libedit)
target_link_libraries(impulse_live PRIVATE PkgConfig::LIBEDIT)

add_library(impulse_paper STATIC
    paper/cmd_paper.cpp paper/cmd_paper_study.cpp paper/cmd_paper_choices.cpp paper/paper_points.cpp)
target_link_libraries(impulse_paper PUBLIC impulse_run impulse_bench)

add_library(impulse_bench STATIC
    bench/cmd_bench.cpp bench/cmd_bench_render.cpp bench/cmd_bench_memory.cpp
    bench/cmd_bench_accuracy.cpp bench/cmd_bench_convergence.cpp bench/bench_measure.cpp)
target_link_libraries(impulse_bench PUBLIC impulse_run)

add_executable(impulse
    cli/main.cpp cli/cmd_run.cpp cli/cmd_diff.cpp cli/cmd_sweep.cpp cli/cmd_model.cpp cli/cmd_live.cpp)
target_link_libraries(impulse PRIVATE impulse_run impulse_live impulse_paper impulse_bench
    PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(impulse PRIVATE IMPULSE_VERSION="${PROJECT_VERSION}")

# The engine alone, for callgrind instruction counts and A/B checks of the event sequence
# (tools/bench/engine_driver.cpp); links nothing but the engine.
add_executable(impulse_engine_driver bench/engine_driver.cpp)
target_link_libraries(impulse_engine_driver PRIVATE impulse_engine)
