# worlds: scenario schema and loader, the mission runner and the `raven`
# command. Depends on everything above it.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/f16/CMakeLists.txt)
  add_subdirectory(f16)
endif()

# The build's git hash, recorded in every run summary: regenerated on every
# build, rewritten only when it changes.
set(RAVEN_BUILD_HASH_CPP ${CMAKE_CURRENT_BINARY_DIR}/build_hash.cpp)
add_custom_target(raven_build_hash
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${RAVEN_BUILD_HASH_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/build_hash.cmake
  BYPRODUCTS ${RAVEN_BUILD_HASH_CPP}
  COMMENT "Recording the build's git hash")

add_library(raven_worlds STATIC scenario.cpp simulation.cpp watchdog.cpp reproduce.cpp metrics.cpp compare.cpp sweep.cpp
  sweep_command.cpp cli.cpp analysis_command.cpp bench_command.cpp ${RAVEN_BUILD_HASH_CPP})
add_dependencies(raven_worlds raven_build_hash)
# raven bench reads its scenarios (circle_pillar.yaml, hover.yaml) from here unless --worlds says otherwise.
set_source_files_properties(bench_command.cpp PROPERTIES
  COMPILE_DEFINITIONS RAVEN_BENCH_WORLDS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_include_directories(raven_worlds PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(raven_worlds
  PUBLIC raven_vehicles raven_formation raven_engine nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp CLI11::CLI11)
# The render command (worlds/render_command.cpp) when the render library exists.
if(TARGET raven_render AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_command.cpp)
  target_sources(raven_worlds PRIVATE render_command.cpp)
  target_link_libraries(raven_worlds PUBLIC raven_render)
  target_compile_definitions(raven_worlds PRIVATE RAVEN_HAVE_RENDER)
endif()
# raven sweep spreads over MPI ranks when Open MPI is found (see worlds/SWEEP.md).
if(RAVEN_HAVE_MPI)
  target_link_libraries(raven_worlds PRIVATE MPI::MPI_CXX)
  target_compile_definitions(raven_worlds PRIVATE RAVEN_HAVE_MPI)
endif()
if(TARGET raven_f16)
  target_link_libraries(raven_worlds PRIVATE raven_f16)
  target_compile_definitions(raven_worlds PRIVATE RAVEN_HAVE_F16
    RAVEN_F16_TUNED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/f16/tuned")
endif()

# The command; its main() is one call into raven_worlds.
add_executable(raven cli/main.cpp)
target_link_libraries(raven PRIVATE raven_worlds)
set_target_properties(raven PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
