# The `fusion` command-line tool: one binary, one file per subcommand (tools/fusion/*_command.cpp);
# the commands over sensor data and the simulator come with their libraries
# (cmake/FusionCliSources.cmake).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
include(${PROJECT_SOURCE_DIR}/cmake/FusionCliSources.cmake)

add_executable(fusion fusion/main.cpp)
fusion_add_cli_commands(fusion)
