# The Fast DDS peer of tests/peers/test_fastdds.py; built by build.sh into target/fastdds-peer.
cmake_minimum_required(VERSION 3.16)
project(fastdds_peer CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
endif()
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
# GENERATED_DIR holds fastddsgen's output for ros_types.idl (build.sh makes it).
add_executable(fastdds_peer
    peer.cpp
    ${GENERATED_DIR}/ros_types.cxx
    ${GENERATED_DIR}/ros_typesPubSubTypes.cxx)
target_include_directories(fastdds_peer PRIVATE ${GENERATED_DIR})
target_link_libraries(fastdds_peer fastrtps fastcdr)
