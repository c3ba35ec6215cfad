# Cross-process system tests (real processes from build/bin, each test on its own DDS domain),
# fault injection, and benchmarks (tests/bench, run by tests/bench/run, not by ctest).

add_library(apo_test_support support/process.cpp)
target_include_directories(apo_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(apo_test_support PRIVATE apo_warnings)

if(BUILD_TESTING)
  add_subdirectory(dds)
  add_subdirectory(systemd)
  add_subdirectory(bag)
  add_subdirectory(sensing)
  add_subdirectory(recognition)
  add_subdirectory(e2e)
  add_subdirectory(supervision)
  add_subdirectory(install)
endif()
add_subdirectory(bench)
# The fuzz targets in the fuzz tree, or the corpus replays in this one.
add_subdirectory(fuzz)
