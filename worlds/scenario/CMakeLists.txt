# raven_scenario: WorldSpec (plain data with defaults), the YAML parser with
# file:line:col errors, --set overrides, and the content hash.
add_library(raven_scenario STATIC scenario.cpp)
target_include_directories(raven_scenario PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(raven_scenario
  PUBLIC raven_vehicles raven_formation raven_engine
  PRIVATE yaml-cpp)
