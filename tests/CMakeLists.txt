find_package(Catch2 2 REQUIRED)
include(Catch)

# Every test (and the impulse processes the CLI tests start) reads the LeakSanitizer
# suppressions: Mesa's OSMesa holds a few allocations until exit (see lsan.supp).
set(IMPULSE_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")

add_library(test_main OBJECT test_main.cpp)
target_link_libraries(test_main PUBLIC Catch2::Catch2)

add_executable(engine_tests
    engine/test_predict.cpp engine/test_collide.cpp engine/test_walls.cpp
    engine/test_collapse.cpp engine/test_gas.cpp engine/test_hopper.cpp engine/test_scene.cpp
    engine/test_measure.cpp engine/test_checkpoint.cpp engine/test_stress.cpp
    engine/test_blocking.cpp)
target_include_directories(engine_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(engine_tests PRIVATE test_main impulse_engine)
# --warn NoTests: a test name that matches nothing fails instead of passing silently.
catch_discover_tests(engine_tests TEST_PREFIX "engine: " TEST_SPEC "~[stress-long]" EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS engine ENVIRONMENT "${IMPULSE_TEST_ENV}")
# The long stress form (1e7 collisions per hard case): its own label, so CI runs it in the release
# build and leaves it out under the sanitizers (ctest -LE stress-long).
catch_discover_tests(engine_tests TEST_PREFIX "stress-long: " TEST_SPEC "[stress-long]" EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS stress-long ENVIRONMENT "${IMPULSE_TEST_ENV}")

# The post-processing of results (tools/analysis: the P(I) model, the P(v) fit), apart from the
# engine as its library is.
add_executable(analysis_tests analysis/test_model.cpp analysis/test_speed_fit.cpp)
target_include_directories(analysis_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(analysis_tests PRIVATE test_main impulse_analysis)
catch_discover_tests(analysis_tests TEST_PREFIX "analysis: " EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS analysis ENVIRONMENT "${IMPULSE_TEST_ENV}")

add_subdirectory(cli)
add_subdirectory(render)

# README's install command into a scratch prefix: the installed binary runs, the scenes and docs
# are where README says.
add_test(NAME "install: cmake --install puts a working impulse, the scenes and the docs under the prefix"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/test_install.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties("install: cmake --install puts a working impulse, the scenes and the docs under the prefix"
    PROPERTIES LABELS install TIMEOUT 120 ENVIRONMENT "${IMPULSE_TEST_ENV}")

# A real scheduler: a single-node Slurm started by the test (root; it installs slurm-wlm and munge
# if missing and stops every daemon it started). Label slurm; CI runs it in the release build.
add_test(NAME "slurm: README's job-array script runs a sweep whose merge equals the local sweep"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/test_slurm.sh $<TARGET_FILE:impulse>)
set_tests_properties("slurm: README's job-array script runs a sweep whose merge equals the local sweep"
    PROPERTIES LABELS slurm TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77 ENVIRONMENT "${IMPULSE_TEST_ENV}")

# The real readers of the trajectories: ASE reads trajectory.xyz, VTK's XML reader each file of
# trajectory.pvd (the test installs python3-ase and python3-vtk9 if missing, as root; else 77).
add_test(NAME "readers: ASE reads trajectory.xyz and VTK reads the trajectory.pvd series"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/readers/test_readers.sh $<TARGET_FILE:impulse>)
set_tests_properties("readers: ASE reads trajectory.xyz and VTK reads the trajectory.pvd series"
    PROPERTIES LABELS readers TIMEOUT 600 SKIP_RETURN_CODE 77 ENVIRONMENT "${IMPULSE_TEST_ENV}")

# The browser view: its JSON API over loopback (curl), and headless Chromium driving the page
# (below). Label browser; CI runs it in the release build.
add_test(NAME "cli: live --serve API: every command, every bad request a 4xx, two clients, quit and SIGINT"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/test_api.sh $<TARGET_FILE:impulse>)
set_tests_properties("cli: live --serve API: every command, every bad request a 4xx, two clients, quit and SIGINT"
    PROPERTIES LABELS cli TIMEOUT 300 ENVIRONMENT "${IMPULSE_TEST_ENV}")
add_test(NAME "cli: live --serve shuts down slow clients that trickle a request past 10 s, and keeps answering others"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/test_trickle.sh $<TARGET_FILE:impulse>)
set_tests_properties("cli: live --serve shuts down slow clients that trickle a request past 10 s, and keeps answering others"
    PROPERTIES LABELS cli TIMEOUT 120 SKIP_RETURN_CODE 77 ENVIRONMENT "${IMPULSE_TEST_ENV}")
# The browser view under hostile load: 16 idle sockets and 50 polling clients (live_load, a
# loopback client bounded in count and time). Label load, run on its own (RUN_SERIAL: its bound
# on the engine's rate compares the engine with itself, so nothing else may run beside it).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB_CLIENT REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(live_load browser/live_load.cpp)
target_link_libraries(live_load PRIVATE PkgConfig::HTTPLIB_CLIENT Threads::Threads)
add_test(NAME "load: live --serve with 16 idle sockets and 50 polling clients: stats p95 < 0.5 s, engine at half its rate or more"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/test_load.sh $<TARGET_FILE:impulse> $<TARGET_FILE:live_load>)
set_tests_properties("load: live --serve with 16 idle sockets and 50 polling clients: stats p95 < 0.5 s, engine at half its rate or more"
    PROPERTIES LABELS load TIMEOUT 120 RUN_SERIAL TRUE ENVIRONMENT "${IMPULSE_TEST_ENV}")
# The page by real input: typing, Enter and clicks in headless Chromium (Debian's) under
# playwright-core (npm, cached in the build folder; it downloads no browser), each step checked
# against /api/stats. The test installs chromium, nodejs and npm when missing (root or sudo).
add_test(NAME "browser: real input in the page (type, refuse, pause/run, save, stop), each step checked against the API"
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/test_page.sh $<TARGET_FILE:impulse> ${CMAKE_BINARY_DIR}/playwright)
set_tests_properties("browser: real input in the page (type, refuse, pause/run, save, stop), each step checked against the API"
    PROPERTIES LABELS browser TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77 ENVIRONMENT "${IMPULSE_TEST_ENV}")

# The pile-orientation analysis (tools/analysis/pile_orientation.py) on lattices with a known answer,
# with Debian's python3 (where python3-numpy installs).
add_test(NAME "analysis: pile_orientation.py finds horizontal and vertical lattice rows, and no order in a gas"
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/analysis/test_pile_orientation.py)
set_tests_properties("analysis: pile_orientation.py finds horizontal and vertical lattice rows, and no order in a gas"
    PROPERTIES LABELS analysis SKIP_RETURN_CODE 77)

# README's scene-key table against the key table itself (printed by tools/scene_keys_table.sh).
add_test(NAME "cli: README's scene-key table is the one the key table prints"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_readme_keys.sh $<TARGET_FILE:impulse> ${PROJECT_SOURCE_DIR})
set_tests_properties("cli: README's scene-key table is the one the key table prints" PROPERTIES LABELS cli)

# Every repository path that README and docs/ name exists (a doc that points at a file not in
# the repository fails); the second test runs the check on a fixture naming a missing file.
file(GLOB IMPULSE_DOCS ${PROJECT_SOURCE_DIR}/docs/*.md ${PROJECT_SOURCE_DIR}/tools/*/README.md)
add_test(NAME "design: every path that README and docs name exists"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_paths.sh ${PROJECT_SOURCE_DIR}
            ${PROJECT_SOURCE_DIR}/README.md ${IMPULSE_DOCS})
add_test(NAME "design: the path check fails on a doc that names a missing file"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_paths.sh ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/docs/bad_paths.md)
set_tests_properties("design: every path that README and docs name exists" PROPERTIES LABELS design)
set_tests_properties("design: the path check fails on a doc that names a missing file" PROPERTIES LABELS design
    PASS_REGULAR_EXPRESSION "bad_paths.md: docs/no-such-file.md does not exist")

# The layering on the sources: engine/ includes only the standard library, Eigen and its own
# headers; render/ never the application layer, CLI11, cpp-httplib or nlohmann-json
# (cmake/check_includes.cmake names each offending include as file:line). The second test runs
# the check on a fixture tree with known bad includes, so the check itself can be seen to fail.
add_test(NAME "design: engine/ and render/ include only what their layer allows"
    COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
add_test(NAME "design: the include check names each bad include of a fixture tree as file:line"
    COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/design/expect_bad.cmake)
set_tests_properties("design: engine/ and render/ include only what their layer allows"
    "design: the include check names each bad include of a fixture tree as file:line" PROPERTIES LABELS design)
