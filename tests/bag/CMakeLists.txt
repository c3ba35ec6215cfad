# apo bag across processes: traffic published by `apo topic pub` is recorded by `apo-bag record`,
# checked in the file, and replayed by `apo-bag play` into `apo topic echo`; damaged files on the
# command line; a recorder killed mid-recording; world models recorded around
# apo-relation-classifier (and apo-planner) and replayed into fresh ones give the same
# transitions (and plans); the camera frames and range images of an `apo demo` run replayed into a
# fresh segmenter, recognizer, classifier and planner give the same transitions and plans.
apo_add_gtest(bag_test
  SOURCES bag_test.cpp
  LIBS recorder_node apo_test_support
  LABELS bag)
add_dependencies(bag_test apo apo-bag)
if(TARGET apo-relation-classifier)
  target_compile_definitions(bag_test PRIVATE APO_HAVE_RELATION_CLASSIFIER=1)
  add_dependencies(bag_test apo-relation-classifier)
  if(TARGET apo-planner)
    target_compile_definitions(bag_test PRIVATE APO_HAVE_PLANNER=1)
    add_dependencies(bag_test apo-planner)
  endif()
endif()
# The sensor-topic replay runs `apo demo` (every stage) and then a fresh pipeline.
set(bag_sensing_stages apo-sensor-sim apo-segmenter apo-recognizer-pcl apo-relation-classifier
  apo-planner apo-executor)
set(bag_have_sensing TRUE)
foreach(stage IN LISTS bag_sensing_stages)
  if(NOT TARGET ${stage})
    set(bag_have_sensing FALSE)
  endif()
endforeach()
if(bag_have_sensing)
  target_compile_definitions(bag_test PRIVATE APO_HAVE_SENSING_PIPELINE=1)
  add_dependencies(bag_test ${bag_sensing_stages})
endif()

# The files open in the MCAP tooling Foxglove and Lichtblick use (@mcap/core, @foxglove/omgidl-*):
# runs only where APO_MCAP_NODE_MODULES names a node_modules folder holding them (see the
# script); skipped otherwise.
add_test(NAME bag_foxglove_tooling
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_check.sh $<TARGET_FILE:bag_bench>
    $<TARGET_FILE:apo-bag>)
set_tests_properties(bag_foxglove_tooling PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS bag)
