# find_package(tyndall): the imported targets tyndall::tyndall (the shared library: link it
# alone) and tyndall::tyndall_static (libtyndall.a, whose private dependencies are found
# here as the build found them: libepoxy, assimp, cJSON, stb through pkg-config, Embree 3).
include(CMakeFindDependencyMacro)
find_dependency(Threads)
find_dependency(PkgConfig)
pkg_check_modules(STB QUIET IMPORTED_TARGET stb)
pkg_check_modules(CJSON QUIET IMPORTED_TARGET libcjson)
pkg_check_modules(ASSIMP QUIET IMPORTED_TARGET assimp)
pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
find_package(embree 3 QUIET)
if(NOT TARGET PkgConfig::STB OR NOT TARGET PkgConfig::CJSON OR NOT TARGET PkgConfig::ASSIMP OR
   NOT TARGET PkgConfig::EPOXY OR NOT TARGET embree)
  message(STATUS "tyndall: the static library's dependencies (stb, libcjson, assimp, epoxy, embree 3) are not all "
                 "found: only tyndall::tyndall (shared) is usable")
endif()
include(${CMAKE_CURRENT_LIST_DIR}/tyndallTargets.cmake)
