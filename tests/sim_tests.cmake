# Tests of the simulator (tests/sim/): geometry of the world and the sensors, the KITTI layout,
# determinism across thread counts, poses, the label coverage of procedural drives, and argument
# errors. Small: seconds of CPU in all.
target_sources(fusion_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_sim_geometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_sim_sensors.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_sim_sequence.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_sim_trajectory_coverage.cpp)
target_link_libraries(fusion_tests PRIVATE fusion_sim)
add_test(NAME sim COMMAND fusion_tests --test-case=sim:*)
