cmake_minimum_required(VERSION 3.25)
project(brushlab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(BRUSHLAB_SANITIZE "Build with -fsanitize=address,undefined" OFF)
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # Paths relative to the source folder, so that clones and build folders
  # share one cache.
  set(_ccache ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
      ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${_ccache})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${_ccache})
endif()

add_compile_options(-Wall -Wextra)
if(BRUSHLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Under AddressSanitizer Eigen stops trusting malloc's alignment and frees
  # with its own scheme, which then mismatches matrices that Debian's
  # (uninstrumented) Ceres allocated. glibc's malloc is 16-byte aligned on
  # the targets we build for, which is all Eigen needs without AVX.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

include(cmake/Dependencies.cmake)
include(cmake/Helpers.cmake)

enable_testing()
include(GoogleTest)

# Includes are by full path from the repository root.
include_directories(${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/brushlab_version.h @ONLY)

# Modules, bottom layer first (see docs/design.md: dependencies point one way).
add_subdirectory(datasets)
add_subdirectory(imaging)
add_subdirectory(acquisition)
add_subdirectory(calibration)
add_subdirectory(modeling)
add_subdirectory(planner)
add_subdirectory(reports)
add_subdirectory(cli)
add_subdirectory(tests)
add_subdirectory(bench)
