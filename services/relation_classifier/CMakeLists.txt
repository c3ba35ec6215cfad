# relation_classifier_core: the ten assembly relations of Ikeuchi & Suehiro (1994), Sec. III-B,
# from contact normals. Pure: Eigen only.
add_library(relation_classifier_core
  src/relation.cpp
)
add_library(apo::relation_classifier_core ALIAS relation_classifier_core)
target_include_directories(relation_classifier_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(relation_classifier_core
  PUBLIC Eigen3::Eigen
  PRIVATE apo_warnings)
apo_register_core(relation_classifier_core)

if(BUILD_TESTING)
  apo_add_gtest(relation_classifier_test
    SOURCES test/relation_test.cpp
    LIBS apo::relation_classifier_core)
endif()
