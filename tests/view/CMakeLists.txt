# raven view's pages in headless Chromium (test_view.py, standard library
# only, over chromedriver's WebDriver API). View.Fly flies the default
# world's compare and a small sweep into the build folder first (a ctest
# fixture), so the pages shown are of this build's outputs; View.Pages then
# runs the page tests in one browser session (a Chromium start is seconds).
# Screenshots: tests/view/screenshots/ in the build folder.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(env "RAVEN_BIN=$<TARGET_FILE:raven>;RAVEN_VIEW_WORK=${CMAKE_CURRENT_BINARY_DIR}/work;RAVEN_VIEW_SHOTS=${CMAKE_CURRENT_BINARY_DIR}/screenshots;PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME View.Fly COMMAND ${Python3_EXECUTABLE} -m unittest -v test_view.Fly
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME View.Pages
           COMMAND ${Python3_EXECUTABLE} -m unittest -v test_view.Compare test_view.Collisions test_view.Sweep test_view.BadFolders
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(View.Fly View.Pages PROPERTIES ENVIRONMENT "${env}" TIMEOUT 300)
  set_tests_properties(View.Fly PROPERTIES FIXTURES_SETUP view_outputs)
  set_tests_properties(View.Pages PROPERTIES FIXTURES_REQUIRED view_outputs)
endif()
