# The `vsgrasp` command-line tool. The grasp library (servoing, task) joins
# here as it is written.
add_executable(vsgrasp
  cli/main.cpp
  cli/cmd_info.cpp
  cli/cmd_demo.cpp
)
target_link_libraries(vsgrasp PRIVATE vsgrasp_clouds CLI11::CLI11 nlohmann_json::nlohmann_json)
