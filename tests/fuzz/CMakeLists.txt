# The fuzz target needs clang's libFuzzer; tools/fuzz.sh configures a separate clang build with
# IMPULSE_FUZZ=ON and runs it for a bounded time.
add_executable(fuzz_scene fuzz_scene.cpp
    ${PROJECT_SOURCE_DIR}/tools/scene_file.cpp)
target_include_directories(fuzz_scene PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(fuzz_scene PRIVATE impulse_engine CLI11::CLI11)
target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
