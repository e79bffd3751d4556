# An ECU-style application built against the INSTALLED engine package, as a user's project would:
#   cmake -S examples/ecu_loop -B build-example -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.22)
project(ecu_loop LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(fusion_odometry REQUIRED)
add_executable(ecu_loop ecu_loop.cpp)
target_link_libraries(ecu_loop PRIVATE fusion::data fusion::engine)
