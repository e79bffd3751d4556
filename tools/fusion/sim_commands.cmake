# `fusion sim`: the synthetic KITTI-format sequence generator (library fusion_sim, src/sim/).
if(NOT TARGET fusion_sim)
  return()
endif()
target_sources(fusion PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fusion/sim_command.cpp)
target_link_libraries(fusion PRIVATE fusion_sim)
