# apo-segmenter: temporal segmentation of the brightness stream (Sec. IV-A).
#   segmenter_core  the motion measure and the task hysteresis (OpenCV + apo_common only)
#   segmenter_node  DDS wiring and conversions
#   apo-segmenter   the executable

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)

add_library(segmenter_core
  src/motion.cpp
  src/params.cpp
  src/segmenter.cpp
)
add_library(apo::segmenter_core ALIAS segmenter_core)
target_include_directories(segmenter_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(segmenter_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(segmenter_core
  PUBLIC opencv_core opencv_imgproc apo::common
  PRIVATE apo_warnings)
apo_register_core(segmenter_core)

add_library(segmenter_node
  src/conversions.cpp
  src/segmenter_node.cpp
)
target_include_directories(segmenter_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(segmenter_node
  PUBLIC apo::segmenter_core apo::dds
  PRIVATE apo_warnings)

add_executable(apo-segmenter src/main.cpp)
target_link_libraries(apo-segmenter PRIVATE segmenter_node apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(segmenter_test
    SOURCES test/motion_test.cpp test/segmenter_test.cpp test/params_test.cpp
    LIBS apo::segmenter_core GTest::gmock
    LABELS sensing)
  apo_add_gtest(segmenter_node_test
    SOURCES test/conversions_test.cpp test/node_test.cpp
    LIBS segmenter_node GTest::gmock
    LABELS sensing)
endif()
