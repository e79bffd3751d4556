# The `fusion` tool's sources, for tools/CMakeLists.txt (the tool) and fuzz/CMakeLists.txt (fuzz_cli,
# which compiles the same commands): the core commands (engine only), the data commands (with
# fusion_data: FUSION_CLI_DATA_COMMANDS) and the simulator command (with fusion_sim:
# FUSION_CLI_SIM_COMMANDS). tools/fusion/app.cpp registers what the definitions say was built.
set(_cli ${PROJECT_SOURCE_DIR}/tools/fusion)
set(FUSION_CLI_CORE_SOURCES
  ${_cli}/app.cpp ${_cli}/info_command.cpp ${_cli}/golden_command.cpp ${_cli}/random_weights_command.cpp)
set(FUSION_CLI_DATA_SOURCES
  ${_cli}/scan_command.cpp ${_cli}/prep_command.cpp ${_cli}/run_command.cpp ${_cli}/network_motion_source.cpp
  ${_cli}/icp_motion_source.cpp ${_cli}/eval_command.cpp)
set(FUSION_CLI_SIM_SOURCES ${_cli}/sim_command.cpp)
unset(_cli)

# Adds the commands that can be built to TARGET (the engine's always; data and sim when their
# libraries exist), with their libraries and the definitions app.cpp reads.
function(fusion_add_cli_commands target)
  target_sources(${target} PRIVATE ${FUSION_CLI_CORE_SOURCES})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tools/fusion)
  # fusion_kernels_internal: `fusion info` lists the kernel tables and the registry
  target_link_libraries(${target} PRIVATE fusion_engine fusion_kernels_internal CLI11::CLI11 nlohmann_json::nlohmann_json)
  if(TARGET fusion_data)
    target_sources(${target} PRIVATE ${FUSION_CLI_DATA_SOURCES})
    target_link_libraries(${target} PRIVATE fusion_data)
    target_compile_definitions(${target} PRIVATE FUSION_CLI_DATA_COMMANDS=1)
  endif()
  if(TARGET fusion_sim)
    target_sources(${target} PRIVATE ${FUSION_CLI_SIM_SOURCES})
    target_link_libraries(${target} PRIVATE fusion_sim)
    target_compile_definitions(${target} PRIVATE FUSION_CLI_SIM_COMMANDS=1)
  endif()
endfunction()
