# raven_formation: pure outer-loop math (Eigen only), thesis chapter 6.
# See formation/README.md.
add_library(raven_formation STATIC
  waypoint_law.cpp
  circle.cpp
  communication.cpp
  health.cpp
  mission.cpp)
raven_library(raven_formation)
target_link_libraries(raven_formation PUBLIC Eigen3::Eigen)
