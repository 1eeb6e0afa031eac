# render: OSMesa off-screen renderer, FreeType text, PNG frames, ffmpeg video, gnuplot plots.
# Reads plain scene/state data; depends on the engine only.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)
# Overlay text: FreeType (Debian libfreetype-dev) drawing DejaVu Sans
# (fonts-dejavu-core). The font file found here is the default; at run time
# $RAVEN_FONT overrides it and render/internal/text.cpp also looks in the
# usual places, so a missing font is a clear error naming the paths, not a
# build failure.
find_package(Freetype REQUIRED)
find_file(RAVEN_FONT_FILE DejaVuSans.ttf
  PATHS /usr/share/fonts /usr/local/share/fonts /opt/homebrew/share/fonts
  PATH_SUFFIXES truetype/dejavu dejavu-sans-fonts dejavu TTF truetype
  NO_DEFAULT_PATH
  DOC "DejaVu Sans, the overlay font of the mission videos")
if(NOT RAVEN_FONT_FILE)
  message(WARNING "DejaVuSans.ttf not found (apt-get install fonts-dejavu-core): "
                  "videos need it at run time, or RAVEN_FONT set to a TrueType file")
endif()

add_library(raven_render STATIC
  antialias.cpp camera.cpp image.cpp renderer.cpp video.cpp plot.cpp plot_f16.cpp plot_sweep.cpp plot_compare.cpp gnuplot.cpp internal/text.cpp
  internal/figure_file.cpp)
raven_library(raven_render)
# OSMesa exports the GL functions itself: never link libGL as well.
target_link_libraries(raven_render
  PUBLIC raven_engine Eigen3::Eigen
  PRIVATE PkgConfig::OSMESA PNG::PNG Freetype::Freetype)
if(RAVEN_FONT_FILE)
  set_property(SOURCE internal/text.cpp APPEND PROPERTY COMPILE_DEFINITIONS "RAVEN_FONT_FILE=\"${RAVEN_FONT_FILE}\"")
endif()

# The benchmarks of render/bench/ (not tests; render/README.md): render_bench.sh
# times `raven render` on mission60.yaml. The anti-aliasing quality bench flies
# that mission, so it is built with the mission renderer
# (worlds/mission_render/bench/aa_quality.cpp); nothing here needs a simulation.
