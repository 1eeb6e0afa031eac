raven_add_test(test_scenario test_scenario.cpp raven_worlds)
raven_add_test(test_simulation test_simulation.cpp raven_worlds)
raven_add_test(test_cli test_cli.cpp raven_worlds)
add_dependencies(test_cli raven)
