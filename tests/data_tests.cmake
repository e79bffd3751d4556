# Tests of the data library (readers, pre-processing, odometry, training cache), compiled into
# fusion_tests. Every test case is named "data/..." so the `data` suite can select them; they build
# their own small synthetic sequences in a temporary folder. With FUSION_KITTI_SAMPLES pointing at a
# folder holding KITTI's 0000000000.bin/.png, two cases also check the real frames (skipped otherwise).
find_package(nlohmann_json REQUIRED)
target_sources(fusion_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_laser_scan.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_camera_image.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_kitti_files.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_kitti_sequence.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_odometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_training_cache.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/test_kitti_metrics.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/test_odometer.cpp   # the embedding API's sensor faults (it decodes PNGs as an application would)
)
target_link_libraries(fusion_tests PRIVATE fusion_data fusion_opencv_imgcodecs nlohmann_json::nlohmann_json)
add_test(NAME data COMMAND fusion_tests --test-case=data/*)
