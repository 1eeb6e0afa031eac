# The scenario parser and validator under libFuzzer. Built only with
# -DRAVEN_FUZZ=ON (clang); see RELIABILITY.md for the run command.
add_executable(fuzz_scenario fuzz_scenario.cpp ${CMAKE_SOURCE_DIR}/worlds/scenario/scenario.cpp)
target_include_directories(fuzz_scenario PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(fuzz_scenario PRIVATE raven_vehicles raven_formation raven_engine yaml-cpp)
target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)
