# The fuzz targets need clang's libFuzzer; tools/fuzz.sh configures a separate clang build with
# IMPULSE_FUZZ=ON and runs each for a bounded time.
add_executable(fuzz_scene fuzz_scene.cpp
    ${PROJECT_SOURCE_DIR}/tools/run/scene_file.cpp)
add_executable(fuzz_checkpoint fuzz_checkpoint.cpp
    ${PROJECT_SOURCE_DIR}/tools/run/scene_file.cpp ${PROJECT_SOURCE_DIR}/tools/run/run_state.cpp)
foreach(t fuzz_scene fuzz_checkpoint)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tools)
    target_link_libraries(${t} PRIVATE impulse_engine CLI11::CLI11)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
