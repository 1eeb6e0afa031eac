# raven_python: the `raven` Python module (pybind11), over raven_experiments
# (and through it raven_sim and raven_scenario), not over the command line.
# Built when pybind11 (Debian: pybind11-dev) and a Python 3 with numpy
# (python3-dev, python3-numpy) are found; pandas (python3-pandas) is needed
# for its DataFrames and its tests. The package is assembled in
# <build>/worlds/python/raven/ (the compiled _raven and raven/__init__.py):
#   PYTHONPATH=build/worlds/python /usr/bin/python3 -c "import raven"
#
# The interpreter: -DPython3_EXECUTABLE=... if given, else the first of the
# system's /usr/bin/python3 and the python3 on PATH that imports numpy (a
# pyenv or venv python3 on PATH often has no numpy). -DRAVEN_PYTHON=OFF skips
# the module.
option(RAVEN_PYTHON "Build the raven Python module when pybind11 and Python with numpy are found" ON)
if(NOT RAVEN_PYTHON)
  message(STATUS "raven Python module: not built (RAVEN_PYTHON=OFF)")
  return()
endif()
# An instrumented module would need the sanitizers' runtime preloaded into
# the interpreter: the reliability builds (RELIABILITY.md) go without it.
if(RAVEN_SANITIZE OR RAVEN_FUZZ)
  message(STATUS "raven Python module: not built (RAVEN_SANITIZE or RAVEN_FUZZ)")
  return()
endif()

# Whether `exe` imports `module`.
function(raven_python_imports exe module result)
  execute_process(COMMAND ${exe} -c "import ${module}" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0)
    set(${result} ON PARENT_SCOPE)
  else()
    set(${result} OFF PARENT_SCOPE)
  endif()
endfunction()

if(NOT Python3_EXECUTABLE)
  find_program(RAVEN_PATH_PYTHON3 python3)
  foreach(candidate /usr/bin/python3 ${RAVEN_PATH_PYTHON3})
    if(EXISTS ${candidate})
      raven_python_imports(${candidate} numpy has_numpy)
      if(has_numpy)
        set(Python3_EXECUTABLE ${candidate} CACHE FILEPATH "The Python of the raven module")
        break()
      endif()
    endif()
  endforeach()
endif()
if(NOT Python3_EXECUTABLE)
  message(STATUS "raven Python module: not built (no python3 that imports numpy; apt-get install python3-numpy)")
  return()
endif()

find_package(Python3 QUIET COMPONENTS Interpreter Development.Module NumPy)
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND OR NOT Python3_Development.Module_FOUND)
  message(STATUS "raven Python module: not built (${Python3_EXECUTABLE}: no Python headers or numpy; "
                 "apt-get install python3-dev python3-numpy)")
  return()
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "raven Python module: not built (pybind11 not found; apt-get install pybind11-dev)")
  return()
endif()

# NO_EXTRAS: no link-time optimisation (nothing to gain in a file of bindings; a
# long serial link) and no stripping.
pybind11_add_module(raven_python MODULE NO_EXTRAS module.cpp)
set_target_properties(raven_python PROPERTIES OUTPUT_NAME _raven
                                              LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/raven)
target_include_directories(raven_python PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(raven_python PRIVATE raven_experiments)
# The static libraries linked into the module are compiled as position-
# independent code (for every user of them: the results stay bit-identical,
# the golden test checks it).
set_target_properties(raven_experiments raven_f16 raven_mission_render raven_sim raven_scenario raven_render raven_vehicles
                      raven_engine raven_formation raven_controllers PROPERTIES POSITION_INDEPENDENT_CODE ON)
configure_file(raven/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/raven/__init__.py COPYONLY)
configure_file(raven/plots.py ${CMAKE_CURRENT_BINARY_DIR}/raven/plots.py COPYONLY)

# For the tests (tests/worlds/CMakeLists.txt): the DataFrame tests need pandas.
raven_python_imports(${Python3_EXECUTABLE} pandas has_pandas)
set(RAVEN_PYTHON_HAS_PANDAS ${has_pandas} CACHE INTERNAL "The raven module's Python imports pandas")
message(STATUS "raven Python module: built for ${Python3_EXECUTABLE} (Python ${Python3_VERSION}, "
               "numpy ${Python3_NumPy_VERSION}, pandas: ${has_pandas}) in ${CMAKE_CURRENT_BINARY_DIR}/raven")
