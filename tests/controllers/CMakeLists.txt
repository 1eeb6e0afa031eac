# Tests for raven_controllers (one executable per source file).
raven_add_test(test_linalg test_linalg.cpp raven_controllers)
raven_add_test(test_adaptive test_adaptive.cpp raven_controllers)
raven_add_test(test_adaptive_config test_adaptive_config.cpp raven_controllers)
raven_add_test(test_analysis test_analysis.cpp raven_controllers)
# The F-16 benchmark (worlds/experiments/f16) runs on the control library alone.
raven_add_test(test_f16 test_f16.cpp raven_f16 raven_cli)  # and the f16 command's options
raven_add_test(test_f16_margin test_f16_margin.cpp raven_f16)
raven_add_test(test_adaptive_readings test_adaptive_readings.cpp raven_controllers)
