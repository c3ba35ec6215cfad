# apo-recognizer (Sec. IV-B): range captures in, world models out, with interchangeable fitters.
#   recognizer_core   the difference range image, regions, candidates, scoring, ray casting, the
#                     Fitter interface (Eigen + OpenCV + apo_common only)
#   recognizer_pcl    the default fitter: face-based, PCL RANSAC planes + point-to-plane ICP
#   recognizer_node   DDS wiring and conversions (serves every fitter)
#   apo-recognizer-pcl  the executable with the PCL fitter
# A second implementation (ppf.cmake, OpenCV surface_matching) adds recognizer_ppf and
# apo-recognizer-ppf on the same node.

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(PCL 1.13 REQUIRED COMPONENTS common sample_consensus segmentation)

add_library(recognizer_core
  src/difference.cpp
  src/fitter.cpp
  src/params.cpp
  src/recognizer.cpp
  src/reference.cpp
  src/render.cpp
  src/scoring.cpp
)
add_library(apo::recognizer_core ALIAS recognizer_core)
target_include_directories(recognizer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(recognizer_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(recognizer_core
  PUBLIC Eigen3::Eigen apo::common
  PRIVATE opencv_core opencv_imgproc apo_warnings)
# Default model directory and workcell when the config names none: the source tree's deploy/.
target_compile_definitions(recognizer_core PRIVATE
  APO_RECOGNIZER_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
apo_register_core(recognizer_core)

add_library(recognizer_pcl
  src/face_model.cpp
  src/faces_pcl.cpp
  src/icp.cpp
  src/pcl_fitter.cpp
)
add_library(apo::recognizer_pcl ALIAS recognizer_pcl)
target_include_directories(recognizer_pcl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(recognizer_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(recognizer_pcl PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(recognizer_pcl
  PUBLIC apo::recognizer_core
  PRIVATE ${PCL_LIBRARIES} apo_warnings)
apo_register_core(recognizer_pcl)

add_library(recognizer_node
  src/conversions.cpp
  src/recognizer_node.cpp
)
target_include_directories(recognizer_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(recognizer_node
  PUBLIC apo::recognizer_core apo::dds
  PRIVATE apo_warnings)

add_executable(apo-recognizer-pcl src/main.cpp)
target_link_libraries(apo-recognizer-pcl PRIVATE recognizer_node apo::recognizer_pcl
  apo_warnings)

if(BUILD_TESTING)
  # Core tests render their scenes with the simulator's range renderer and noise model.
  apo_add_gtest(recognizer_test
    SOURCES
      test/difference_test.cpp
      test/render_test.cpp
      test/recognizer_test.cpp
      test/params_test.cpp
      test/reference_test.cpp
    LIBS apo::recognizer_core apo::sensor_sim_core GTest::gmock
    LABELS sensing)
  apo_add_gtest(recognizer_pcl_test
    SOURCES test/pcl_fitter_test.cpp test/scenario_test.cpp
    LIBS apo::recognizer_pcl apo::sensor_sim_core GTest::gmock
    LABELS sensing)
  apo_add_gtest(recognizer_node_test
    SOURCES test/conversions_test.cpp test/node_test.cpp
    LIBS recognizer_node apo::recognizer_pcl apo::sensor_sim_core GTest::gmock
    LABELS sensing)
  foreach(t recognizer_test recognizer_pcl_test recognizer_node_test)
    # Fallback for running the binaries by hand; ctest sets APO_SOURCE_DIR.
    target_compile_definitions(${t} PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()

# The second implementation (OpenCV surface_matching PPF), when present.
include(${CMAKE_CURRENT_SOURCE_DIR}/ppf.cmake OPTIONAL)
