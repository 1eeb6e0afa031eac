# A controller of your own in C++, built against the installed Raven:
#   cmake -S examples/cpp_controller -B build-example -DCMAKE_PREFIX_PATH=<Raven's prefix>
#   cmake --build build-example && build-example/baseline_outside <prefix>/share/raven/worlds/ch3_hover_failure.yaml
cmake_minimum_required(VERSION 3.25)
project(raven_cpp_controller LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(Raven 0.1 REQUIRED)
add_executable(baseline_outside main.cpp)
target_link_libraries(baseline_outside PRIVATE Raven::raven_sim)
