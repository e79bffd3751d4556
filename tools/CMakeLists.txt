# The `fusion` command-line tool: one binary, one file per subcommand (tools/fusion/*_command.cpp).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(fusion
  fusion/main.cpp
  fusion/app.cpp
  fusion/info_command.cpp
  fusion/golden_command.cpp
  fusion/random_weights_command.cpp
)
target_link_libraries(fusion PRIVATE fusion_engine CLI11::CLI11 nlohmann_json::nlohmann_json)

# Subcommands over sensor data (scan, prep, sim, ...) are added by this file when present.
if(FUSION_BUILD_DATA)
  include(${CMAKE_CURRENT_SOURCE_DIR}/fusion/data_commands.cmake OPTIONAL)
endif()

# The simulator subcommand (fusion sim) when its library is present.
include(${CMAKE_CURRENT_SOURCE_DIR}/fusion/sim_commands.cmake OPTIONAL)
