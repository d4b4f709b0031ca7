cmake_minimum_required(VERSION 3.25)
project(ibl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(IBL_BUILD_TESTS "Build the tests" ON)
option(IBL_BUILD_BENCH "Build the benchmarks" ON)
option(IBL_BUILD_GL "Build the OpenGL front end (OSMesa): ibl::gl and ibl render" ON)
option(IBL_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
# libFuzzer targets (fuzz/, `make fuzz`): clang only, in a build folder of
# their own; everything is compiled with coverage + ASan + UBSan.
option(IBL_FUZZ "Build the libFuzzer targets of fuzz/ (clang)" OFF)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
# Debian's OpenImageIO target lists /usr/include/opencv4, which does not exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  list(FILTER _oiio_inc EXCLUDE REGEX "opencv4")
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc}")
endif()
find_package(Imath CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET GLOBAL OpenColorIO)
find_package(glm CONFIG REQUIRED)
# TBB: a well-kept work-stealing scheduler; beats a hand-written thread pool.
find_package(TBB CONFIG REQUIRED)
# CLI11: subcommands, --help and usage errors for the CLI.
find_package(CLI11 CONFIG REQUIRED)
# nlohmann-json: JSON output for `info --json`, `sh`, reports.
find_package(nlohmann_json CONFIG REQUIRED)
if(IBL_BUILD_GL)
  # OSMesa: offscreen GL 4.5 core (llvmpipe); never libGL in the same binary.
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET GLOBAL osmesa)
endif()

# -Wno-psabi: GCC's note that 32-byte vector arguments changed ABI in GCC
# 4.6, printed at every call of the always-inlined four-lane math of
# libibl/src/simd_math.h (never called across an ABI boundary)
# -Werror=switch: a switch over an enum lists every value (no default:), so
# a new layout, kernel or method fails to compile where it is not handled
set(IBL_WARNINGS -Wall -Wextra -Wno-psabi -Werror=switch)
if(IBL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(IBL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "IBL_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # -mavx2: clang 14 (Debian 12) refuses the 32-byte vector arguments of
  # libibl/src/simd_math.h in the baseline clone of a target_clones function
  # (a hard error before clang 15, even always-inlined); this build only runs
  # on the machine that built it.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -mavx2 -mfma)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(libibl)
if(IBL_FUZZ)
  add_subdirectory(fuzz)
endif()
add_subdirectory(tools)

if(IBL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IBL_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
