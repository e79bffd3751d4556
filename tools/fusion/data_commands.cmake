# Subcommands over sensor data: `fusion scan` (one Velodyne scan through the laser pre-processing),
# `fusion prep` (a KITTI sequence -> the training cache), `fusion run` (a model over a sequence) and
# `fusion eval` (KITTI metrics). They link the data library.
target_sources(fusion PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/fusion/data_commands.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fusion/scan_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fusion/prep_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fusion/run_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fusion/eval_command.cpp
)
target_link_libraries(fusion PRIVATE fusion_data)
