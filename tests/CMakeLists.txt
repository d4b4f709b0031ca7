find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB IBL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(NOT IBL_BUILD_GL)
  list(FILTER IBL_TEST_SOURCES EXCLUDE REGEX "test_gl(_[a-z_]+)?\\.cpp$")
endif()
add_executable(ibl_tests ${IBL_TEST_SOURCES})
target_compile_options(ibl_tests PRIVATE ${IBL_WARNINGS})
target_include_directories(ibl_tests PRIVATE ${PROJECT_SOURCE_DIR}/libibl/src)
# OpenImageIO: the tests' independent reader and writer of fixtures (the
# library reads EXR without it).
target_link_libraries(ibl_tests PRIVATE ibl::ibl ibl::scene ibl::reference GTest::gtest_main TBB::tbb nlohmann_json::nlohmann_json
                      OpenImageIO::OpenImageIO Imath::Imath OpenEXR::OpenEXR)
if(IBL_BUILD_GL)
  target_link_libraries(ibl_tests PRIVATE ibl::gl PkgConfig::OSMESA)
endif()
target_compile_definitions(ibl_tests PRIVATE
  IBL_PROBE_MANIFEST="${PROJECT_SOURCE_DIR}/probes/manifest.json"
  IBL_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  IBL_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# (no dependency on ibl_cli: the unit tests never run the CLI, so the ASan
# pass builds the library and the tests only; the CLI scripts below need it)
gtest_discover_tests(ibl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# CLI tests are shell scripts: tests/cli/*.sh, each run with the ibl binary path.
file(GLOB IBL_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
if(NOT IBL_BUILD_GL)
  list(FILTER IBL_CLI_TESTS EXCLUDE REGEX "cli/(render|bench_render)\\.sh$")  # `ibl render` is not built
endif()
foreach(t ${IBL_CLI_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${t} $<TARGET_FILE:ibl_cli> ${CMAKE_CURRENT_BINARY_DIR}/cli-tmp/${name})
  set_tests_properties(cli.${name} PROPERTIES TIMEOUT 300)
endforeach()

# The installed package works for a consumer: find_package(ibl CONFIG).
add_test(NAME install.examples COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_examples.sh
  ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install-tmp)
set_tests_properties(install.examples PROPERTIES TIMEOUT 600)

# GoogleTest's header in every test file: compiled once (both the Release and
# the sanitizer pass build these files).
target_precompile_headers(ibl_tests PRIVATE <gtest/gtest.h> <vector> <string> <cmath> <functional>)
