cmake_minimum_required(VERSION 3.18)
project(tyndall VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

option(TYN_WERROR "Treat warnings as errors" OFF)
option(TYN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TYN_BUILD_TESTS "Build the test suite" ON)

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

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# --- the library -----------------------------------------------------------------------
add_library(tyndall
  src/model/util.c
  src/model/quad.c
  src/model/phase.c
  src/model/gamma.c
  src/model/dss.c
  src/model/surface.c
  src/model/reference.c
  src/io/image.c
)
target_include_directories(tyndall PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(tyndall PUBLIC m Threads::Threads PRIVATE PkgConfig::STB)

# --- the command -------------------------------------------------------------------------
add_executable(tyndall_cli
  apps/tyndall/main.c
  apps/tyndall/cmd_tables.c
)
set_target_properties(tyndall_cli PROPERTIES OUTPUT_NAME tyndall)
target_link_libraries(tyndall_cli PRIVATE tyndall)

install(TARGETS tyndall tyndall_cli)
install(DIRECTORY include/tyndall DESTINATION include)

if(TYN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
