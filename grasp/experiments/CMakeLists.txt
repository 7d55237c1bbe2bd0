# vsgrasp_experiments: campaigns (their specs, results and reports) and, built
# with VSGRASP_WITH_SIM, the simulated trial, its referee and its reference
# databases. It sits above the grasp task (grasp/) and the simulated drivers
# (drivers/sim), so neither depends on the other.
add_library(vsgrasp_experiments src/campaign.cpp src/process_pool.cpp)
target_include_directories(vsgrasp_experiments PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(vsgrasp_experiments PUBLIC vsgrasp_grasp)
if(VSGRASP_WITH_SIM)
  target_sources(vsgrasp_experiments PRIVATE src/sim_trial.cpp src/sim_referee.cpp src/sim_database.cpp)
  target_link_libraries(vsgrasp_experiments PUBLIC vsgrasp_sim)
endif()
vsgrasp_install_library(vsgrasp_experiments)
