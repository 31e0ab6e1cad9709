# impulse_render: OSMesa (CPU OpenGL), libpng, FFmpeg's libraries and FreeType. Sees snapshots
# and walls (plain structs from the engine's headers), never the engine's internals.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)

# The GLSL sources become a C++ table at build time, so the binary needs no shader files.
file(GLOB SHADER_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag)
set(EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(OUTPUT ${EMBEDDED}
    COMMAND ${CMAKE_COMMAND} "-DSHADERS=${SHADER_FILES}" -DOUT=${EMBEDDED}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
    DEPENDS ${SHADER_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_shaders.cmake
    COMMENT "Embedding GLSL shaders"
    VERBATIM)

add_library(impulse_render
    gl_context.cpp shader.cpp canvas.cpp font.cpp image.cpp video.cpp disk_renderer.cpp plot.cpp
    frame_sink.cpp ${EMBEDDED})
target_include_directories(impulse_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Only the engine's plain headers (snapshot, walls, queue) are used; linking the library also
# carries its include path and Eigen.
target_link_libraries(impulse_render PUBLIC impulse_engine
    PRIVATE PkgConfig::OSMESA PkgConfig::FFMPEG PNG::PNG Freetype::Freetype)
# The yuv420p conversion's byte loops are vectorised only with the vectoriser on, which -O2 in
# GCC 12 leaves to a very cheap cost model that refuses them (-fopt-info-vec: "relevant stmt not
# supported"); integer arithmetic, so the output is the same bytes either way.
set_source_files_properties(video.cpp PROPERTIES COMPILE_OPTIONS "-ftree-vectorize;-fvect-cost-model=dynamic")
