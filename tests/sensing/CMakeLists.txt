# Sensing across components: the segmenter on every shipped scenario rendered by the simulator
# (in-process), the scenarios' relation paths against the relation classifier, and the sensor
# simulator and segmenter as processes.

# segmentation_test: every task of every shipped scenario within +-2 frames, no false task.
apo_add_gtest(segmentation_test
  SOURCES segmentation_test.cpp
  LIBS apo::sensor_sim_core apo::segmenter_core
  LABELS sensing)
target_compile_definitions(segmentation_test PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# observability_test: the manipulated object of every task of every shipped scenario is well
# visible in its post range capture (enough pixels; two non-parallel faces or one seen whole).
apo_add_gtest(observability_test
  SOURCES observability_test.cpp
  LIBS apo::sensor_sim_core
  LABELS sensing)
target_compile_definitions(observability_test PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# scenario_paths_test: the scenarios together produce the thirteen task models (Fig. 10).
if(TARGET relation_classifier_core)
  apo_add_gtest(scenario_paths_test
    SOURCES scenario_paths_test.cpp
    LIBS apo::sensor_sim_core apo::relation_classifier_core
    LABELS sensing)
  target_compile_definitions(scenario_paths_test PRIVATE
    APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# sensing_pipeline_test: apo-sensor-sim and apo-segmenter as processes on the paper scenario.
apo_add_gtest(sensing_pipeline_test
  SOURCES sensing_pipeline_test.cpp
  LIBS apo::dds apo::sensor_sim_core apo_test_support
  LABELS sensing)
target_compile_definitions(sensing_pipeline_test PRIVATE
  APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(sensing_pipeline_test apo-sensor-sim apo-segmenter)
