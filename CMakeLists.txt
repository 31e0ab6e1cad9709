cmake_minimum_required(VERSION 3.25)
project(impulse VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the engine's speed figures are only meaningful optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# -O2 rather than CMake's -O3 default: measured no faster for the event loop, and smaller.
# No -ffast-math anywhere: the root formulas rely on IEEE semantics (see engine/predict.h).
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# A second CI build runs the whole suite under AddressSanitizer and UndefinedBehaviorSanitizer.
option(IMPULSE_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(IMPULSE_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
    add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

if(IMPULSE_FUZZ)
    # The engine and the readers instrumented too: coverage guides the fuzzers into the parsers.
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
endif()
add_subdirectory(engine)
if(NOT IMPULSE_FUZZ)
    add_subdirectory(render)
    add_subdirectory(tools)
    # `cmake --install build --prefix ~/.local`: the binary (self-contained: shaders are compiled
    # in, the font is the system's), the shipped scenes and the documentation.
    include(GNUInstallDirs)
    install(TARGETS impulse RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    install(DIRECTORY media/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/impulse/scenes
            FILES_MATCHING PATTERN "*.toml")
    install(FILES README.md LICENSE CITATION.cff DESTINATION ${CMAKE_INSTALL_DOCDIR})
    install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
    # README's picture, so that the installed README shows it too.
    install(FILES media/hopper-frame.png DESTINATION ${CMAKE_INSTALL_DOCDIR}/media)
endif()

option(IMPULSE_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
if(IMPULSE_FUZZ)
    find_package(CLI11 REQUIRED)
    add_subdirectory(tests/fuzz)
    return()
endif()

include(CTest)
if(BUILD_TESTING)
    add_subdirectory(tests)
endif()
