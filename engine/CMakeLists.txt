# impulse_engine: Eigen and the standard library only (no GL, FFmpeg, CLI11 or files).
add_library(impulse_engine
    scene.cpp scene_keys.cpp walls.cpp hopper.cpp cells.cpp engine.cpp
    observe/blocking.cpp observe/flow.cpp observe/virial.cpp observe/histogram.cpp observe/frequent.cpp
    observe/measurements.cpp observe/snapshots.cpp)
target_include_directories(impulse_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The end-of-run histogram queries sum runs of 32-bit counts (FineHistogram::count_range, total);
# GCC 12's -O2 cost model leaves those loops scalar. The flags apply to the whole file, but without
# -fassociative-math GCC keeps every floating-point sum in its order, so nothing rounds otherwise.
# GCC's flags only: clang (the fuzzing build) refuses -fvect-cost-model=dynamic.
set_source_files_properties(observe/histogram.cpp PROPERTIES COMPILE_OPTIONS
    "$<$<CXX_COMPILER_ID:GNU>:-ftree-vectorize;-fvect-cost-model=dynamic>")
target_link_libraries(impulse_engine PUBLIC Eigen3::Eigen)
find_package(Threads REQUIRED)
target_link_libraries(impulse_engine PUBLIC Threads::Threads)
# The same promise at configure time: a library added to the engine's link line above, beyond
# Eigen and Threads, stops the configuration (the include rule is the tests' design label).
get_target_property(engine_links impulse_engine LINK_LIBRARIES)
foreach(lib IN LISTS engine_links)
    if(NOT lib MATCHES "^(Eigen3::Eigen|Threads::Threads)$")
        message(FATAL_ERROR "impulse_engine may link only Eigen and Threads, not ${lib}")
    endif()
endforeach()
