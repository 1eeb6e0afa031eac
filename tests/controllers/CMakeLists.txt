# Tests for raven_controllers (one executable per source file).
raven_add_test(test_linalg test_linalg.cpp raven_controllers)
raven_add_test(test_adaptive test_adaptive.cpp raven_controllers)
raven_add_test(test_adaptive_config test_adaptive_config.cpp raven_controllers)
