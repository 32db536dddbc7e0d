pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test-out)

function(tyn_unit_test name)
  add_executable(${name} ${name}.c testutil.c)
  target_link_libraries(${name} PRIVATE tyndall PkgConfig::CMOCKA)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE TYN_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}" _DEFAULT_SOURCE)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS unit
    ENVIRONMENT "TYN_TEST_OUT=${CMAKE_BINARY_DIR}/test-out")
endfunction()

tyn_unit_test(test_quad)
tyn_unit_test(test_phase)
tyn_unit_test(test_medium)
tyn_unit_test(test_dss)
tyn_unit_test(test_extreme)
tyn_unit_test(test_surface)
tyn_unit_test(test_geom)
tyn_unit_test(test_reach)
tyn_unit_test(test_spot)
tyn_unit_test(test_scene)
tyn_unit_test(test_import)
tyn_unit_test(test_image)
target_link_libraries(test_image PRIVATE PkgConfig::STB) # stb_image reads the PNGs back
tyn_unit_test(test_ref)

# The GL renderer against the reference (llvmpipe headless in CI): label gl.
foreach(t test_gl test_gl_api test_embed test_baseline)
  tyn_unit_test(${t})
  target_sources(${t} PRIVATE testutil_gl.c)
  target_link_libraries(${t} PRIVATE PkgConfig::EPOXY)
  set_tests_properties(${t} PROPERTIES LABELS gl)
endforeach()

# The soak: thousands of frames of a changing scene, GL objects and memory must not grow
# (`make soak` runs 10,000 frames; this short run keeps it working under make test).
add_executable(soak soak.c)
target_link_libraries(soak PRIVATE tyndall PkgConfig::EPOXY)
target_include_directories(soak PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_definitions(soak PRIVATE TYN_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_test(NAME soak_short COMMAND soak 300)
set_tests_properties(soak_short PROPERTIES LABELS gl)

# Figure 1 shows its volumetric shadows: the scatter and full panels differ enough.
add_test(NAME fig1_contrast COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_fig1.sh $<TARGET_FILE:tyndall_cli> ${CMAKE_SOURCE_DIR}
         ${CMAKE_BINARY_DIR}/test-out/fig1)
set_tests_properties(fig1_contrast PROPERTIES LABELS cli)

# The command line: help, version, bad options, the tables demo.
add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:tyndall_cli> ${CMAKE_BINARY_DIR}/test-out/cli)
set_tests_properties(cli PROPERTIES LABELS cli)

# Installing, and building the embedding example against the installed copy.
add_test(NAME install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
         ${CMAKE_BINARY_DIR}/test-out/install)
set_tests_properties(install PROPERTIES LABELS cli)

# The viewer under Xvfb, driven by a script, against headless renders of the same state.
add_test(NAME view COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_view.sh $<TARGET_FILE:tyndall_cli> ${CMAKE_SOURCE_DIR}
         ${CMAKE_BINARY_DIR}/test-out/view)
set_tests_properties(view PROPERTIES LABELS cli)

# `tyndall bench --quick`: completes, sane numbers, outputs written, cache reused.
add_test(NAME bench COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_bench.sh $<TARGET_FILE:tyndall_cli> ${CMAKE_BINARY_DIR}/test-out/bench)
set_tests_properties(bench PROPERTIES LABELS cli)
