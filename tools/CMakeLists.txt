find_package(CLI11 REQUIRED)

add_executable(impulse main.cpp cmd_run.cpp cmd_bench.cpp cmd_model.cpp cmd_sweep.cpp scene_file.cpp simulate.cpp output.cpp interrupt.cpp trajectory.cpp)
target_link_libraries(impulse PRIVATE impulse_engine CLI11::CLI11)
target_compile_definitions(impulse PRIVATE IMPULSE_VERSION="${PROJECT_VERSION}")
