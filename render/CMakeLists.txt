# render: OSMesa off-screen renderer, PNG frames, ffmpeg video, gnuplot plots.
# Reads plain scene/state data; depends on the engine only.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)

add_library(raven_render STATIC
  camera.cpp image.cpp renderer.cpp video.cpp plot.cpp plot_f16.cpp plot_sweep.cpp internal/font.cpp)
raven_library(raven_render)
# OSMesa exports the GL functions itself: never link libGL as well.
target_link_libraries(raven_render
  PUBLIC raven_engine Eigen3::Eigen
  PRIVATE PkgConfig::OSMESA PNG::PNG)

# Benchmark (not a test): simulate + render + encode frames per second.
# Built with the worlds (it needs a simulation) from worlds/sim/mission_renderer.cpp's
# `raven render --benchmark`; see render/README.md.
