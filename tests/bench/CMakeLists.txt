# Benchmarks (Google Benchmark). Each measures a target against its baseline in the same run.
# Run them with tests/bench/run (not part of ctest).

# relation_bench: assembly-relation classification vs. brute-force Gaussian-sphere sampling.
add_executable(relation_bench relation_bench.cpp)
target_link_libraries(relation_bench PRIVATE apo::relation_classifier_core benchmark::benchmark
  apo_warnings)

# dds_bench: wrapper vs raw Fast DDS latency (64 B, 1.2 MB); 1.2 MB range images at 30 Hz.
add_executable(dds_bench dds_bench.cpp)
target_link_libraries(dds_bench PRIVATE apo::dds apo_warnings)

# contacts_bench: contact extraction + classification on the paper's scenes; broadphase vs all face
# pairs in an environment of 1,000 objects.
add_executable(contacts_bench contacts_bench.cpp)
target_include_directories(contacts_bench PRIVATE
  ${PROJECT_SOURCE_DIR}/services/relation_classifier/test)
target_compile_definitions(contacts_bench PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(contacts_bench PRIVATE apo::relation_classifier_core benchmark::benchmark
  apo_warnings)

# bag_bench: the recorder's CPU while recording 640x480 frames at 30 Hz plus all other topics;
# a one-minute recording replayed at 10x into readers, counting what is lost.
add_executable(bag_bench bag_bench.cpp)
target_link_libraries(bag_bench PRIVATE recorder_node apo_test_support apo_warnings)
add_dependencies(bag_bench apo-bag)

# sensing_bench: segmenter core vs OpenCV's MOG2 on the same 640 x 480 frames; range image and
# brightness frame rendering of the paper scene (tests/bench/sensing_bench.cpp has the targets).
if(TARGET segmenter_core AND TARGET sensor_sim_core)
  find_package(OpenCV 4 REQUIRED COMPONENTS core video)
  add_executable(sensing_bench sensing_bench.cpp)
  target_compile_definitions(sensing_bench PRIVATE APO_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(sensing_bench PRIVATE apo::segmenter_core apo::sensor_sim_core
    opencv_video benchmark::benchmark apo_warnings)
endif()

# executor_bench: the paper's three tasks and every shipped scenario (loaded by the sensor
# simulator's core), planned by the planner's core and executed in Bullet; simulated seconds per
# wall second (at least 20x real time asked).
add_executable(executor_bench executor_bench.cpp
  ${PROJECT_SOURCE_DIR}/services/executor/test/scenes.cpp)
target_include_directories(executor_bench PRIVATE ${PROJECT_SOURCE_DIR}/services/executor/test)
target_compile_definitions(executor_bench PRIVATE
  EXECUTOR_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(executor_bench PRIVATE apo::executor_core apo::sensor_sim_core
  benchmark::benchmark apo_warnings)

# e2e_latency: apo demo over the real processes; from each task's last camera frame to its
# verified execution result (at most 500 ms plus the segmenter's settle time asked).
add_executable(e2e_latency e2e_latency.cpp)
target_compile_definitions(e2e_latency PRIVATE APO_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  APO_BENCH_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
target_link_libraries(e2e_latency PRIVATE apo::dds apo_test_support nlohmann_json::nlohmann_json
  apo_warnings)
add_dependencies(e2e_latency apo)

# recognition_bench: both recognizers (PCL faces; OpenCV PPF when built) and a PCL FPFH +
# SampleConsensusPrerejective + ICP baseline on seeded random placements (accuracy, time).
if(TARGET recognizer_core AND TARGET recognizer_pcl AND TARGET sensor_sim_core)
  find_package(PCL 1.13 REQUIRED COMPONENTS common features filters registration)
  add_executable(recognition_bench recognition_bench.cpp)
  target_include_directories(recognition_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(recognition_bench PRIVATE ${PCL_DEFINITIONS}
    APO_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(recognition_bench PRIVATE apo::recognizer_pcl apo::recognizer_core
    apo::sensor_sim_core ${PCL_LIBRARIES} apo_warnings)
  if(TARGET recognizer_ppf)
    target_compile_definitions(recognition_bench PRIVATE APO_BENCH_HAVE_PPF)
    target_link_libraries(recognition_bench PRIVATE recognizer_ppf)
  endif()
endif()

# correction_bench: the relation classifier's observation correction (correct_task: fine
# localization, ODL, wrong-relation repair) on seeded noisy observations of every shipped
# scenario, against no correction and the recognizer's settling heuristic.
if(TARGET recognizer_core AND TARGET sensor_sim_core)
  add_executable(correction_bench correction_bench.cpp)
  target_compile_definitions(correction_bench PRIVATE APO_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(correction_bench PRIVATE apo::relation_classifier_core
    apo::recognizer_core apo::sensor_sim_core apo_warnings)
endif()
