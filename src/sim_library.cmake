# The synthetic KITTI-format sequence generator `fusion_sim` (world, sensors, sequence writer).
# It needs Eigen3 and OpenCV imgcodecs for PNG; Debian's libopencv-imgcodecs-dev has no CMake
# config, so the headers and the two libraries are found by hand. The engine does not depend on it;
# it uses the engine's AreaResizer for network-size camera output.
# Built with the data library (FUSION_BUILD_DATA, which also needs OpenCV; src/CMakeLists.txt).
find_package(Eigen3 REQUIRED NO_MODULE)
find_path(FUSION_OPENCV_INCLUDE_DIR opencv2/imgcodecs.hpp PATHS /usr/include/opencv4 PATH_SUFFIXES opencv4 REQUIRED)
find_library(FUSION_OPENCV_IMGCODECS opencv_imgcodecs REQUIRED)
find_library(FUSION_OPENCV_CORE opencv_core REQUIRED)

add_library(fusion_sim
  sim/trajectory.cpp
  sim/world.cpp
  sim/world_build.cpp
  sim/shading.cpp
  sim/sensors.cpp
  sim/png.cpp
  sim/sequence.cpp
)
add_library(fusion::sim ALIAS fusion_sim)
target_include_directories(fusion_sim
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/sim)
target_include_directories(fusion_sim SYSTEM PRIVATE ${FUSION_OPENCV_INCLUDE_DIR})
target_link_libraries(fusion_sim PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE fusion_engine ${FUSION_OPENCV_IMGCODECS} ${FUSION_OPENCV_CORE})
