# raven_scenario: WorldSpec (plain data with defaults), the YAML parser with
# file:line:col errors, --set overrides, and the content hash. Files by stage:
# field (the located YAML reader), overrides, parse (the order of sections),
# parse_world / parse_vehicles / parse_mission (the sections), validate
# (checks across sections), load (files and the hash), resolved (the
# WorldSpec written back as YAML, every key filled in), commands (a
# controller's command in time).
add_library(raven_scenario STATIC
  field.cpp overrides.cpp parse.cpp parse_world.cpp parse_vehicles.cpp parse_mission.cpp parse_air.cpp validate.cpp load.cpp
  resolved.cpp commands.cpp)
raven_library(raven_scenario)
target_link_libraries(raven_scenario
  PUBLIC raven_vehicles raven_formation raven_engine
  PRIVATE yaml-cpp)
