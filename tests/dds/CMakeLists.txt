apo_add_gtest(topics_test
  SOURCES topics_test.cpp
  LIBS apo::idl apo_test_support)
# The tests run the CLI; make sure it is built first.
add_dependencies(topics_test apo)
