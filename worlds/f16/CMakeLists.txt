# raven_f16: the F-16 time-delay benchmark (thesis 4.2.3) and the `raven f16`
# subcommand (worlds/f16/f16_command.h). See worlds/f16/RESULTS.md.
add_library(raven_f16 STATIC f16.cpp f16_command.cpp f16_margin.cpp)
target_include_directories(raven_f16 PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(raven_f16 PUBLIC raven_controllers CLI11::CLI11
                      PRIVATE NLopt::nlopt nlohmann_json::nlohmann_json)
if(NOT DEFINED RAVEN_GIT_HASH)
  set(RAVEN_GIT_HASH "unknown")
endif()
target_compile_definitions(raven_f16 PRIVATE
  RAVEN_F16_TUNED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tuned"
  RAVEN_F16_GIT_HASH="${RAVEN_GIT_HASH}")
