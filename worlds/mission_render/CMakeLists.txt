# raven_mission_render: the observer that renders a mission while it flies
# (MissionRenderer: frames to ffmpeg and/or PNG files), the static scene of a
# scenario and the check of render options. The one place where a simulation
# meets the renderer: raven_sim never draws, and render/ knows no simulation.
add_library(raven_mission_render STATIC mission_renderer.cpp)
raven_library(raven_mission_render)
target_link_libraries(raven_mission_render PUBLIC raven_sim raven_render)

# Benchmark (not a test): quality (edge error against a supersampled
# reference) and render cost of the anti-aliasing modes on frames of
# render/bench/mission60.yaml; see render/README.md.
add_executable(raven_aa_quality bench/aa_quality.cpp)
target_link_libraries(raven_aa_quality PRIVATE raven_mission_render)
target_compile_definitions(raven_aa_quality PRIVATE RAVEN_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
