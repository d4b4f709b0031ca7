# libFuzzer targets (`make fuzz`, README "Tests"). Built only with
# -DIBL_FUZZ=ON and clang; each links the library parts it fuzzes and, for
# the CLI-side parsers (layout detection, the --queries CSV), their sources.
set(IBL_FUZZ_CLI_SOURCES ${PROJECT_SOURCE_DIR}/tools/cli_common.cpp ${PROJECT_SOURCE_DIR}/tools/cli_probe.cpp
                         ${PROJECT_SOURCE_DIR}/tools/query_file.cpp)

function(ibl_fuzz_target name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tools)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(${name} PRIVATE ${IBL_WARNINGS})
endfunction()

ibl_fuzz_target(fuzz_probe ${IBL_FUZZ_CLI_SOURCES})
target_link_libraries(fuzz_probe PRIVATE ibl::ibl CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)

ibl_fuzz_target(fuzz_queries ${IBL_FUZZ_CLI_SOURCES})
target_link_libraries(fuzz_queries PRIVATE ibl::ibl CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)

ibl_fuzz_target(fuzz_scene)
target_link_libraries(fuzz_scene PRIVATE ibl::scene ibl::ibl)
