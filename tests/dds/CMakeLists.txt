apo_add_gtest(topics_test
  SOURCES topics_test.cpp
  LIBS apo::dds apo_test_support)
# The tests run the CLI; make sure it is built first.
add_dependencies(topics_test apo)

add_test(NAME loopback_only COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/loopback_only_test.sh)
set_tests_properties(loopback_only PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE
  ENVIRONMENT "APO_BIN_DIR=${PROJECT_BINARY_DIR}/bin")

if(TARGET apo-relation-classifier)
  apo_add_gtest(service_test
    SOURCES service_test.cpp
    LIBS apo::dds apo_test_support)
  add_dependencies(service_test apo apo-relation-classifier)
endif()
