# test_install.sh: the embedding example built against an installed tyndall through
# find_package, once with the shared library (tyndall::tyndall), once with the static one.
cmake_minimum_required(VERSION 3.18)
project(fog_client LANGUAGES C)
find_package(tyndall 0.1 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
add_executable(fog_shared ${EXAMPLE})
target_link_libraries(fog_shared PRIVATE tyndall::tyndall PkgConfig::GLFW PkgConfig::EPOXY m)
add_executable(fog_static ${EXAMPLE})
target_link_libraries(fog_static PRIVATE tyndall::tyndall_static PkgConfig::GLFW PkgConfig::EPOXY m)
