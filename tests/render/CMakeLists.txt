# Tests of the renderer (pixels of known scenes) and of `raven render` / `raven plot`.
raven_add_test(test_renderer test_renderer.cpp raven_render)
raven_add_test(test_render_cli test_render_cli.cpp raven_render)
raven_add_test(test_mission_renderer test_mission_renderer.cpp raven_mission_render raven_experiments)
raven_add_test(test_video test_video.cpp raven_render)
