# apo-sensor-sim: the stand-in for the paper's TV camera and range finder (Sec. IV-A, IV-B).
#   sensor_sim_core  scenarios, ray casting, range and brightness rendering, the simulator and its
#                    ground truth (Eigen + apo_common only)
#   sensor_sim_node  DDS wiring and conversions
#   apo-sensor-sim   the executable

add_library(sensor_sim_core
  src/arm.cpp
  src/brightness_renderer.cpp
  src/clock.cpp
  src/noise.cpp
  src/params.cpp
  src/range_renderer.cpp
  src/ray_cast.cpp
  src/scenario.cpp
  src/scene.cpp
  src/simulator.cpp
)
add_library(apo::sensor_sim_core ALIAS sensor_sim_core)
target_include_directories(sensor_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sensor_sim_core
  PUBLIC Eigen3::Eigen apo::common
  PRIVATE apo_warnings)
# Default scenario directory when the config names none: the source tree's deploy/.
target_compile_definitions(sensor_sim_core PRIVATE
  APO_SENSOR_SIM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
apo_register_core(sensor_sim_core)

add_library(sensor_sim_node
  src/conversions.cpp
  src/sensor_sim_node.cpp
)
target_include_directories(sensor_sim_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sensor_sim_node
  PUBLIC apo::sensor_sim_core apo::dds
  PRIVATE apo_warnings)

add_executable(apo-sensor-sim src/main.cpp)
target_link_libraries(apo-sensor-sim PRIVATE sensor_sim_node apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(sensor_sim_test
    SOURCES
      test/range_renderer_test.cpp
      test/brightness_renderer_test.cpp
      test/scenario_test.cpp
      test/simulator_test.cpp
      test/params_test.cpp
      test/clock_test.cpp
    LIBS apo::sensor_sim_core apo_test_support GTest::gmock
    LABELS sensing)
  apo_add_gtest(sensor_sim_node_test
    SOURCES test/conversions_test.cpp test/node_test.cpp
    LIBS sensor_sim_node GTest::gmock
    LABELS sensing)
  foreach(t sensor_sim_test sensor_sim_node_test)
    # Fallback for running the binaries by hand; ctest sets APO_SOURCE_DIR.
    target_compile_definitions(${t} PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
