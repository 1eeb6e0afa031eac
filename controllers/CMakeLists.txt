# raven_controllers: pure control math (Eigen only). See controllers/README.md.
add_library(raven_controllers STATIC
  linalg.cpp
  plant.cpp
  adaptive.cpp
  analysis.cpp)
raven_library(raven_controllers)
target_link_libraries(raven_controllers PUBLIC Eigen3::Eigen)

# Table 4.4: update cost per law (Google Benchmark; not a ctest test).
if(benchmark_FOUND)
  add_executable(raven_bench_controllers bench/bench_controllers.cpp)
  target_link_libraries(raven_bench_controllers PRIVATE raven_controllers benchmark::benchmark)
endif()
