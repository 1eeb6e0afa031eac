# The scenario parser and validator under libFuzzer. Built only with
# -DRAVEN_FUZZ=ON (clang); see RELIABILITY.md for the run command.
# raven_scenario is built with the fuzzer's instrumentation (the top-level
# RAVEN_FUZZ compile options), so the target links the library itself.
add_executable(fuzz_scenario fuzz_scenario.cpp)
target_include_directories(fuzz_scenario PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(fuzz_scenario PRIVATE raven_scenario yaml-cpp)
target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)
