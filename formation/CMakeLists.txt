# raven_formation: pure outer-loop math (Eigen only), thesis chapter 6.
# See formation/README.md.
add_library(raven_formation STATIC
  waypoint_law.cpp
  circle.cpp)
target_include_directories(raven_formation PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(raven_formation PUBLIC Eigen3::Eigen)
