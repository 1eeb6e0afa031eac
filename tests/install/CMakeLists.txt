# cmake --install of this build tree into a scratch prefix: the installed raven
# runs on the data of its prefix alone, and find_package(Raven) works from
# another project. The tests install the existing build (nothing is rebuilt)
# and take the install lock: two installs at once would share the build
# tree's install_manifest.txt.
# The consumer project links the installed static libraries: under the
# sanitizer or fuzzer build those need the sanitizer runtimes too.
set(consumer_flags "")
if(RAVEN_SANITIZE OR RAVEN_FUZZ)
  set(consumer_flags "-fsanitize=address,undefined")
endif()
add_executable(test_install test_install.cpp)
target_link_libraries(test_install PRIVATE GTest::gtest GTest::gtest_main)
target_include_directories(test_install PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(test_install PRIVATE
  RAVEN_SOURCE_ROOT="${CMAKE_SOURCE_DIR}"
  RAVEN_BUILD_DIR="${CMAKE_BINARY_DIR}"
  RAVEN_CMAKE_COMMAND="${CMAKE_COMMAND}"
  RAVEN_CMAKE_GENERATOR="${CMAKE_GENERATOR}"
  RAVEN_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
  RAVEN_CONSUMER_FLAGS="${consumer_flags}"
  RAVEN_INSTALL_BINDIR="${CMAKE_INSTALL_BINDIR}"
  RAVEN_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
  RAVEN_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}")
add_dependencies(test_install raven)
gtest_discover_tests(test_install DISCOVERY_TIMEOUT 60
  PROPERTIES RESOURCE_LOCK raven_install TIMEOUT 600 ENVIRONMENT "RAVEN_BIN=$<TARGET_FILE:raven>")
