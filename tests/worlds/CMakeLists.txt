raven_add_test(test_scenario test_scenario.cpp raven_experiments)
raven_add_test(test_simulation test_simulation.cpp raven_experiments)
raven_add_test(test_env test_env.cpp raven_experiments)
raven_add_test(test_air test_air.cpp raven_experiments)
raven_add_test(test_cli test_cli.cpp raven_experiments)
add_dependencies(test_cli raven)
# The command line: suggestions, output names, raven f16 alone, where data is read from.
raven_add_test(test_cli_usage test_cli_usage.cpp)
add_dependencies(test_cli_usage raven)
# Families of mistakes over every instance the binary has: numeric options, outputs, fallbacks.
raven_add_test(test_cli_families test_cli_families.cpp)
add_dependencies(test_cli_families raven)
raven_add_test(test_inner_loops test_inner_loops.cpp raven_experiments)
raven_add_test(test_swarm test_swarm.cpp raven_experiments)
raven_add_test(test_health_monitor test_health_monitor.cpp raven_experiments)
raven_add_test(test_mission_manager test_mission_manager.cpp raven_experiments)
raven_add_test(test_sweep test_sweep.cpp raven_experiments)
add_dependencies(test_sweep raven)
if(RAVEN_HAVE_MPI)
  target_compile_definitions(test_sweep PRIVATE RAVEN_TEST_HAVE_MPI)
endif()
raven_add_test(test_analysis_cli test_analysis_cli.cpp raven_experiments)
add_dependencies(test_analysis_cli raven)
raven_add_test(test_invalid_corpus test_invalid_corpus.cpp)
add_dependencies(test_invalid_corpus raven)
raven_add_test(test_watchdog test_watchdog.cpp raven_experiments)
add_dependencies(test_watchdog raven)
raven_add_test(test_golden test_golden.cpp raven_experiments)
# The resolved scenario (raven config, scenario.resolved.yaml) flies as the original.
raven_add_test(test_resolved test_resolved.cpp raven_experiments)
add_dependencies(test_resolved raven)
# A rotor's complete loss (lambda 0) flown to the end: down, not a fault.
raven_add_test(test_complete_loss test_complete_loss.cpp raven_experiments)
# The fault-tolerant loop (vehicles/ftc.h) through a rotor's complete loss.
raven_add_test(test_ftc test_ftc.cpp raven_experiments)
raven_add_test(test_dynamics_sim test_dynamics_sim.cpp raven_experiments)
add_dependencies(test_dynamics_sim raven)
raven_add_test(test_reproduce test_reproduce.cpp raven_experiments)
add_dependencies(test_reproduce raven)
raven_add_test(test_fuzz_regressions test_fuzz_regressions.cpp raven_experiments)
# raven bench --quick: the CI smoke run of the performance harness (no timing thresholds).
raven_add_test(test_bench test_bench.cpp raven_experiments)
add_dependencies(test_bench raven)
# The raven Python module (worlds/python/), when it is built: test_python.py
# run by its Python with the module's build folder on PYTHONPATH, one ctest
# per test class (Python.Run, Python.Errors, ...). They compare with the
# `raven` binary's outputs for the same scenario and seed.
if(TARGET raven_python)
  if(RAVEN_PYTHON_HAS_PANDAS)
    foreach(cls Run Errors Compare Sweep Readme Interrupt Plots Env OwnController)
      add_test(NAME Python.${cls}
               COMMAND ${Python3_EXECUTABLE} -m unittest -v test_python.${cls}
               WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      set_tests_properties(Python.${cls} PROPERTIES ENVIRONMENT
        "PYTHONPATH=$<TARGET_FILE_DIR:raven_python>/..;RAVEN_BIN=$<TARGET_FILE:raven>;RAVEN_SOURCE_ROOT=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
    endforeach()
  else()
    message(STATUS "raven Python module: its tests need pandas (apt-get install python3-pandas); not registered")
  endif()
endif()
# The battery of generated worlds (worlds/tools/battery.py): the first six
# worlds of seed 1 flown with every inner loop at its default gains and both
# outer loops; it fails if a run faults, a vehicle without a failure goes
# down, or a vehicle leaves the room (the failed vehicle going down is
# reported, not a failure).
if(NOT Python3_EXECUTABLE)
  find_package(Python3 QUIET COMPONENTS Interpreter)
endif()
if(Python3_EXECUTABLE)
  add_test(NAME Battery.Subset
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/worlds/tools/battery.py --subset 6 --seed 1 --check
                   --jobs 2 --raven $<TARGET_FILE:raven> --out ${CMAKE_CURRENT_BINARY_DIR}/battery)
  set_tests_properties(Battery.Subset PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  # The six worlds of seed 1 that had a bad run before the gain rule flew
  # the world's velocity steps (vehicles/INNER_LOOPS.md, "A battery of
  # generated worlds"): five without a loop delay, one at 30 ms.
  add_test(NAME Battery.VelocitySteps
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/worlds/tools/battery.py --worlds 65,83,117,126,167,188
                   --seed 1 --check --jobs 2 --raven $<TARGET_FILE:raven>
                   --out ${CMAKE_CURRENT_BINARY_DIR}/battery_velocity)
  set_tests_properties(Battery.VelocitySteps PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
raven_add_test(test_delay_design test_delay_design.cpp raven_experiments)
