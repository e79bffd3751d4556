# The data library `fusion_data` (src/data, include/fusion/data): errors, PNG decoding, the KITTI
# odometry and raw readers, the training cache written by `fusion prep`, KITTI pose files, the KITTI
# metrics. Above the engine in the chain (src/CMakeLists.txt).
# It links the engine only for the ordinal classes (fusion::ordinal_class, fusion::paper_config);
# the engine never depends on it. OpenCV is used for PNG decoding only (imgcodecs + core, no
# imgproc); Debian's libopencv-imgcodecs-dev ships no CMake config, hence find_path/find_library.
find_path(FUSION_OPENCV_INCLUDE_DIR opencv2/imgcodecs.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(FUSION_OPENCV_IMGCODECS_LIBRARY opencv_imgcodecs REQUIRED)
find_library(FUSION_OPENCV_CORE_LIBRARY opencv_core REQUIRED)

# OpenCV imgcodecs as one target, for fusion_data and for the tests that write PNG fixtures.
add_library(fusion_opencv_imgcodecs INTERFACE)
target_include_directories(fusion_opencv_imgcodecs SYSTEM INTERFACE ${FUSION_OPENCV_INCLUDE_DIR})
target_link_libraries(fusion_opencv_imgcodecs INTERFACE ${FUSION_OPENCV_IMGCODECS_LIBRARY} ${FUSION_OPENCV_CORE_LIBRARY})

add_library(fusion_data
  data/data_error.cpp
  data/text_lines.cpp
  data/kitti_files.cpp
  data/kitti_sequence.cpp
  data/training_cache.cpp
  data/camera_image.cpp
  data/pose_file.cpp
  data/kitti_metrics.cpp
)
add_library(fusion::data ALIAS fusion_data)
set_target_properties(fusion_data PROPERTIES EXPORT_NAME data)
target_include_directories(fusion_data
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fusion_data PUBLIC fusion_engine OpenMP::OpenMP_CXX PRIVATE fusion_opencv_imgcodecs)
