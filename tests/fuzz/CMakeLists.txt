# The fuzz targets need clang's libFuzzer; tools/fuzz.sh configures a separate clang build with
# IMPULSE_FUZZ=ON and runs each for a bounded time.
# toml++ is compiled header-only into the targets here (TOML_HEADER_ONLY=1), so that libFuzzer's
# coverage and the sanitizers see inside the TOML parser; Debian's shared libtomlplusplus, which
# the impulse binary links, is not instrumented.
find_package(tomlplusplus 3 REQUIRED)
get_target_property(TOMLPP_INCLUDE tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
add_executable(fuzz_scene fuzz_scene.cpp
    ${PROJECT_SOURCE_DIR}/tools/run/scene_file.cpp)
add_executable(fuzz_checkpoint fuzz_checkpoint.cpp
    ${PROJECT_SOURCE_DIR}/tools/run/scene_file.cpp ${PROJECT_SOURCE_DIR}/tools/run/run_state.cpp)
foreach(t fuzz_scene fuzz_checkpoint)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tools ${TOMLPP_INCLUDE})
    target_compile_definitions(${t} PRIVATE TOML_HEADER_ONLY=1)
    target_link_libraries(${t} PRIVATE impulse_engine)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
