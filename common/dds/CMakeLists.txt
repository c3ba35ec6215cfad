# apo_dds: RAII participant / typed writer and reader / WaitSet loop over Fast DDS 2.9, the QoS
# presets, the topic table, service_main and the heartbeat.

# The default profile is compiled in, so a service started without any configuration still keeps
# to loopback and shared memory.
set(APO_LOOPBACK_PROFILE ${PROJECT_SOURCE_DIR}/deploy/fastdds/loopback.xml)
file(READ ${APO_LOOPBACK_PROFILE} APO_LOOPBACK_PROFILE_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${APO_LOOPBACK_PROFILE})
configure_file(src/loopback_profile.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/loopback_profile.hpp
  @ONLY)

add_library(apo_dds
  src/conversions.cpp
  src/loop.cpp
  src/participant.cpp
  src/qos.cpp
  src/service.cpp
)
add_library(apo::dds ALIAS apo_dds)
target_include_directories(apo_dds
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(apo_dds
  PUBLIC apo::idl apo::common fastrtps fastcdr Threads::Threads
  PRIVATE apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(dds_test
    SOURCES test/participant_test.cpp test/loop_test.cpp test/conversions_test.cpp
    LIBS apo::dds)
endif()
