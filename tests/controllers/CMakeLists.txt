# Tests for raven_controllers (one executable per source file).
raven_add_test(test_linalg test_linalg.cpp raven_controllers)
