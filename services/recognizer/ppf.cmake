# The second recognizer implementation (Sec. IV-B), included by CMakeLists.txt:
#   recognizer_ppf      the PPF fitter: OpenCV surface_matching (Drost et al. point pair
#                       features and the module's ICP) and a polygon/silhouette polish
#                       (Eigen, OpenCV, apo_common; registered as a core: no DDS, no IDL)
#   apo-recognizer-ppf  the executable: the shared recognizer node with the PPF fitter
# Debian's libopencv-contrib-dev ships the module (libopencv_surface_matching.so.4.6).

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc surface_matching)

add_library(recognizer_ppf src/ppf_fitter.cpp)
add_library(apo::recognizer_ppf ALIAS recognizer_ppf)
target_include_directories(recognizer_ppf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(recognizer_ppf SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(recognizer_ppf
  PUBLIC apo::recognizer_core
  PRIVATE opencv_core opencv_imgproc opencv_surface_matching apo_warnings)
apo_register_core(recognizer_ppf)

add_executable(apo-recognizer-ppf src/main_ppf.cpp)
target_link_libraries(apo-recognizer-ppf PRIVATE recognizer_node apo::recognizer_ppf
  apo_warnings)

if(BUILD_TESTING)
  # Renders its scenes with the simulator's range finder and noise model; regions come from the
  # recognizer core's difference image, as in the pipeline.
  apo_add_gtest(recognizer_ppf_test
    SOURCES test/ppf_fitter_test.cpp
    LIBS apo::recognizer_ppf apo::sensor_sim_core opencv_core GTest::gmock
    LABELS sensing)
  # cv::setNumThreads, to show the result does not depend on it.
  target_include_directories(recognizer_ppf_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  # Fallback for running the binary by hand; ctest sets APO_SOURCE_DIR.
  target_compile_definitions(recognizer_ppf_test PRIVATE
    APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
