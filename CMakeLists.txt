cmake_minimum_required(VERSION 3.18)
project(tyndall VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

option(TYN_WERROR "Treat warnings as errors" OFF)
option(TYN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TYN_BUILD_TESTS "Build the test suite" ON)
option(TYN_FUZZ "Build the libFuzzer targets (clang)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wno-unused-parameter)
if(TYN_WERROR)
  add_compile_options(-Werror)
endif()
if(TYN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_definitions(_POSIX_C_SOURCE=200809L)
if(TYN_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in the library too
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
find_package(embree 3 REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)

# GLSL kept as files, embedded as C strings named by their file names.
file(GLOB TYN_SHADER_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/gl/shaders/*.vert
     ${CMAKE_CURRENT_SOURCE_DIR}/src/gl/shaders/*.frag ${CMAKE_CURRENT_SOURCE_DIR}/src/gl/shaders/*.glsl
     ${CMAKE_CURRENT_SOURCE_DIR}/src/gl/shaders/*.comp)
# model.h's constants as GLSL #defines (model_defines.glsl, generated)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/model_defines.glsl
  COMMAND ${CMAKE_COMMAND} -DHEADER=${CMAKE_CURRENT_SOURCE_DIR}/include/tyndall/model.h
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/model_defines.glsl -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/glsl_defines.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/tyndall/model.h ${CMAKE_CURRENT_SOURCE_DIR}/cmake/glsl_defines.cmake
  COMMENT "Generating model_defines.glsl from model.h"
  VERBATIM)
list(APPEND TYN_SHADER_FILES ${CMAKE_CURRENT_BINARY_DIR}/model_defines.glsl)
string(REPLACE ";" "|" TYN_SHADER_FILES_ARG "${TYN_SHADER_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/shaders.c
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/shaders.c -DSYMBOL=tyn__shaders -DKEEP_EXT=1
          "-DINPUTS=${TYN_SHADER_FILES_ARG}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${TYN_SHADER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding the shaders"
  VERBATIM)

# The built-in scenes: scenes/*.json embedded as C strings.
file(GLOB TYN_SCENE_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/*.json)
string(REPLACE ";" "|" TYN_SCENE_FILES_ARG "${TYN_SCENE_FILES}")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenes.c
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/builtin_scenes.c -DSYMBOL=tyn__builtin_scenes
          "-DINPUTS=${TYN_SCENE_FILES_ARG}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  DEPENDS ${TYN_SCENE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed.cmake
  COMMENT "Embedding the built-in scenes"
  VERBATIM)

# --- the library: one set of objects (position-independent), a static and a shared one --
add_library(tyndall_objects OBJECT
  src/base/base.c
  src/model/util.c
  src/model/quad.c
  src/model/phase.c
  src/model/gamma.c
  src/model/dss.c
  src/model/surface.c
  src/model/reference.c
  src/model/reach.c
  src/model/spot.c
  src/model/sun.c
  src/model/grid.c
  src/geom/bvh.c
  src/geom/mesh.c
  src/geom/shadow.c
  src/scene/scene.c
  src/scene/procedural.c
  src/scene/json.c
  src/scene/json_read.c
  src/scene/load.c
  src/scene/import.c
  src/io/image.c
  src/ref/ref.c
  src/ref/scene.c
  src/ref/direct.c
  src/ref/iss.c
  src/gl/context.c
  src/gl/state.c
  src/gl/program.c
  src/gl/frame.c
  src/gl/cube_maps.c
  src/gl/pass_shadow_map.c
  src/gl/pass_surface.c
  src/gl/pass_shadow.c
  src/gl/pass_light.c
  src/gl/pass_present.c
  src/gl/effect.c
  src/gl/effect_instances.c
  src/gl/effect_maps.c
  src/gl/iss_occluded.c
  src/gl/light_grid.c
  src/gl/light_point.c
  src/gl/light_spot.c
  src/gl/light_sun.c
  src/gl/renderer.c
  src/gl/baseline.c
  src/gl/baseline_inputs.c
  src/gl/baseline_march.c
  src/gl/baseline_froxel.c
  ${CMAKE_CURRENT_BINARY_DIR}/shaders.c
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenes.c
)
set_target_properties(tyndall_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(TYN_PRIVATE_DEPS PkgConfig::STB PkgConfig::CJSON PkgConfig::ASSIMP embree PkgConfig::EPOXY)
target_include_directories(tyndall_objects PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tyndall_objects PRIVATE ${TYN_PRIVATE_DEPS})
# tyndall (static, libtyndall.a; exported as tyndall::tyndall_static) and tyndall_shared
# (libtyndall.so; exported as tyndall::tyndall): the shared one's users link it alone
foreach(t tyndall tyndall_shared)
  if(t STREQUAL tyndall)
    add_library(${t} STATIC $<TARGET_OBJECTS:tyndall_objects>)
    set_target_properties(${t} PROPERTIES EXPORT_NAME tyndall_static)
  else()
    add_library(${t} SHARED $<TARGET_OBJECTS:tyndall_objects>)
    set_target_properties(${t} PROPERTIES OUTPUT_NAME tyndall EXPORT_NAME tyndall VERSION ${PROJECT_VERSION}
                          SOVERSION ${PROJECT_VERSION_MAJOR})
  endif()
  target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:include>)
  target_link_libraries(${t} PUBLIC m Threads::Threads PRIVATE ${TYN_PRIVATE_DEPS})
endforeach()

# --- the command -------------------------------------------------------------------------
add_executable(tyndall_cli
  apps/tyndall/main.c
  apps/tyndall/cmd_tables.c
  apps/tyndall/cmd_info.c
  apps/tyndall/cmd_compare.c
  apps/tyndall/cmd_reference.c
  apps/tyndall/cmd_render.c
  apps/tyndall/cmd_view.c
  apps/tyndall/view_overlay.c
  apps/tyndall/cmd_bench.c
  apps/tyndall/bench_cache.c
  apps/tyndall/bench_report.c
  apps/tyndall/bench_engine.c
)
set_target_properties(tyndall_cli PROPERTIES OUTPUT_NAME tyndall)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
target_link_libraries(tyndall_cli PRIVATE tyndall PkgConfig::GLFW PkgConfig::STB PkgConfig::EPOXY)

# --- install: the library, its headers, a pkg-config file, the command ---------------------
include(GNUInstallDirs)
install(TARGETS tyndall tyndall_shared EXPORT tyndallTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS tyndall_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES examples/fog_over_my_scene.c DESTINATION ${CMAKE_INSTALL_DATADIR}/tyndall/examples)
# find_package(tyndall): tyndall::tyndall (shared), tyndall::tyndall_static
install(EXPORT tyndallTargets NAMESPACE tyndall:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tyndall)
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tyndallConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES cmake/tyndallConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/tyndallConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tyndall)
install(DIRECTORY include/tyndall DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# relocatable: the prefix is found from where the .pc file lies (cmake --install --prefix)
set(TYN_PC_PREFIX "\${pcfiledir}/..")
string(REPLACE "/" ";" _tyn_libdir_parts "${CMAKE_INSTALL_LIBDIR}")
foreach(_part IN LISTS _tyn_libdir_parts)
  string(APPEND TYN_PC_PREFIX "/..")
endforeach()
configure_file(cmake/tyndall.pc.in ${CMAKE_CURRENT_BINARY_DIR}/tyndall.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tyndall.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# --- the embedding example (GLFW), built here too so that it keeps compiling ------------
add_executable(fog_over_my_scene examples/fog_over_my_scene.c)
target_link_libraries(fog_over_my_scene PRIVATE tyndall PkgConfig::GLFW PkgConfig::EPOXY)

if(TYN_FUZZ)
  add_executable(fuzz_scene tests/fuzz/fuzz_scene.c)
  target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_scene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(fuzz_scene PRIVATE tyndall)
  add_executable(fuzz_mesh tests/fuzz/fuzz_mesh.c)
  target_compile_options(fuzz_mesh PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_mesh PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_mesh PRIVATE tyndall)
endif()

if(TYN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
