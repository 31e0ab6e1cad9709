# cmake -DROOT=<source tree> -P check_includes.cmake
# The layering the libraries promise, checked on the sources themselves (the linker only sees
# what is linked, not a header included for its inline code):
#   engine/  the C++ standard library, Eigen, the compiler's SSE2 intrinsics (<emmintrin.h>, the
#            neighbour scan's two lanes) and engine's own headers, nothing else;
#   render/  its own headers and engine's (the plain structs it draws), the standard library and
#            the system libraries it wraps (GL, FFmpeg, libpng, FreeType), never the
#            application layer (tools/: run, cli, live, paper, bench, analysis) nor CLI11,
#            cpp-httplib or nlohmann-json.
# Prints every offending include as file:line and fails; prints a count and succeeds otherwise.
cmake_minimum_required(VERSION 3.25)
if(NOT ROOT)
    message(FATAL_ERROR "check_includes.cmake: pass -DROOT=<source tree>")
endif()

# C++20's standard headers, and the C headers in their <cxxx> form.
set(STD_HEADERS
    algorithm any array atomic barrier bit bitset cassert cctype cerrno cfenv cfloat charconv chrono cinttypes
    climits clocale cmath codecvt compare complex concepts condition_variable coroutine csetjmp csignal cstdarg
    cstddef cstdint cstdio cstdlib cstring ctime cuchar cwchar cwctype deque exception execution filesystem
    format forward_list fstream functional future initializer_list iomanip ios iosfwd iostream istream iterator
    latch limits list locale map memory memory_resource mutex new numbers numeric optional ostream queue random
    ranges ratio regex scoped_allocator semaphore set shared_mutex source_location span sstream stack stdexcept
    stop_token streambuf string string_view syncstream system_error thread tuple type_traits typeindex typeinfo
    unordered_map unordered_set utility valarray variant vector version)
# The application layer's folders and libraries render must not see.
set(RENDER_FORBIDDEN_QUOTED "^(run|cli|live|paper|bench|analysis|tools)/")
set(RENDER_FORBIDDEN_ANGLED "^(CLI/|httplib|nlohmann/)")

set(bad "")
set(checked 0)

# Every include of every C++ file under `dir`, as "file|line|delimiter|name" (delimiter '<' or '"').
function(scan_includes dir out_var)
    file(GLOB_RECURSE files "${ROOT}/${dir}/*.h" "${ROOT}/${dir}/*.cpp" "${ROOT}/${dir}/*.hpp")
    set(found "")
    foreach(f IN LISTS files)
        # Lines as a list: ';' and brackets (list syntax to CMake) become harmless first.
        file(READ "${f}" content)
        string(REGEX REPLACE "[][;]" "_" content "${content}")
        string(REPLACE "\n" ";" lines "${content}")
        set(n 0)
        foreach(line IN LISTS lines)
            math(EXPR n "${n} + 1")
            if(line MATCHES "^[ \t]*#[ \t]*include[ \t]*([<\"])([^>\"]+)[>\"]")
                file(RELATIVE_PATH rel "${ROOT}" "${f}")
                # One entry per include: file|line|delimiter|name.
                list(APPEND found "${rel}|${n}|${CMAKE_MATCH_1}|${CMAKE_MATCH_2}")
            endif()
        endforeach()
    endforeach()
    set(${out_var} "${found}" PARENT_SCOPE)
endfunction()

# Sets file, line, delim, name and here (the including file's folder) from one entry of
# scan_includes, and counts it as checked. A macro: the variables are the caller's.
macro(unpack_include entry)
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 file)
    list(GET parts 1 line)
    list(GET parts 2 delim)
    list(GET parts 3 name)
    math(EXPR checked "${checked} + 1")
    get_filename_component(here "${ROOT}/${file}" DIRECTORY)
endmacro()

scan_includes(engine engine_includes)
foreach(e IN LISTS engine_includes)
    unpack_include("${e}")
    if(delim STREQUAL "<")
        if(name IN_LIST STD_HEADERS OR name MATCHES "^Eigen/" OR name STREQUAL "emmintrin.h")
            continue()
        endif()
        list(APPEND bad "${file}:${line}: #include <${name}>: engine/ may include only the standard library, Eigen, <emmintrin.h> and its own headers")
    elseif(EXISTS "${here}/${name}" OR EXISTS "${ROOT}/engine/${name}")
        continue()
    else()
        list(APPEND bad "${file}:${line}: #include \"${name}\": not one of engine's own headers")
    endif()
endforeach()

scan_includes(render render_includes)
foreach(e IN LISTS render_includes)
    unpack_include("${e}")
    if(delim STREQUAL "<")
        if(name MATCHES "${RENDER_FORBIDDEN_ANGLED}")
            list(APPEND bad "${file}:${line}: #include <${name}>: render/ may not use CLI11, cpp-httplib or nlohmann-json")
        endif()
    elseif(name MATCHES "${RENDER_FORBIDDEN_QUOTED}")
        list(APPEND bad "${file}:${line}: #include \"${name}\": render/ may not include the application layer (tools/)")
    elseif(NOT (EXISTS "${here}/${name}" OR EXISTS "${ROOT}/render/${name}" OR EXISTS "${ROOT}/engine/${name}"))
        list(APPEND bad "${file}:${line}: #include \"${name}\": neither render's nor engine's header")
    endif()
endforeach()

if(checked EQUAL 0)
    message(FATAL_ERROR "check_includes: no includes found under ${ROOT}/engine or ${ROOT}/render")
endif()
if(bad)
    # NOTICE prints each as it is (FATAL_ERROR would rewrap the lines).
    foreach(b IN LISTS bad)
        message(NOTICE "${b}")
    endforeach()
    list(LENGTH bad count)
    message(FATAL_ERROR "check_includes: ${count} include(s) break the layering")
endif()
message(STATUS "check_includes: ${checked} includes in engine/ and render/ keep the layering")
