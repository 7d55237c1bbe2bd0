include(GoogleTest)

# The third-party datasets (docs/datasets.md); tests that need them skip when they are
# absent. VSGRASP_DATA: the environment's at configure time, else this cache entry,
# whose default is ../shared/data beside the repository when it exists, else where
# scripts/fetch_datasets.sh puts them.
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/data")
  get_filename_component(_vsgrasp_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
elseif(NOT "$ENV{XDG_DATA_HOME}" STREQUAL "")
  set(_vsgrasp_data "$ENV{XDG_DATA_HOME}/vsgrasp/data")
else()
  set(_vsgrasp_data "$ENV{HOME}/.local/share/vsgrasp/data")
endif()
set(VSGRASP_DATA "${_vsgrasp_data}" CACHE PATH "Folder of the third-party datasets (docs/datasets.md)")
if(NOT "$ENV{VSGRASP_DATA}" STREQUAL "")
  set(VSGRASP_DATA "$ENV{VSGRASP_DATA}" CACHE PATH "Folder of the third-party datasets (docs/datasets.md)" FORCE)
endif()
unset(VSGRASP_SHARED_DATA CACHE)  # the entry's former name
set(VSGRASP_SHARED_DATA "${VSGRASP_DATA}")
message(STATUS "vsgrasp datasets (VSGRASP_DATA): ${VSGRASP_DATA}")

function(vsgrasp_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    VSGRASP_SHARED_DATA="${VSGRASP_SHARED_DATA}"
    VSGRASP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
  # Simulated trials in lock-step (configs/worlds compute.mode overridden): reproducible
  # outcomes on a loaded or sanitised build; tests of measured compute build their own clock.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "VSGRASP_SIM_COMPUTE=free")
endfunction()

vsgrasp_test(test_clouds
  clouds/test_frames.cpp
  clouds/test_io.cpp
  clouds/test_config.cpp
  clouds/test_organise.cpp
  clouds/test_runtime.cpp
  clouds/test_pcd_reader.cpp
  clouds/test_sensor_layouts.cpp
  clouds/test_crash_handler.cpp)
# -rdynamic: the crash handler's tests look for an exported function's name in a backtrace.
set_target_properties(test_clouds PROPERTIES ENABLE_EXPORTS ON)
# pcl_io: PCL's own PCD writer and reader, to check ours against (test_pcd_reader.cpp).
target_link_libraries(test_clouds PRIVATE vsgrasp_clouds opencv_imgcodecs ${PCL_IO_LIBRARIES})

# The command-line tool, run as a user would: exit codes and messages.
add_test(NAME cli.version COMMAND vsgrasp --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "vsgrasp [0-9]+\\.[0-9]+")
if(VSGRASP_WITH_SIM)
  add_test(NAME cli.suite COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_cli.sh $<TARGET_FILE:vsgrasp>
           ${VSGRASP_SHARED_DATA} ${PROJECT_SOURCE_DIR})
  # Under ASan on a loaded machine it took 1060 s, near ctest's default limit of 1500 s.
  set_tests_properties(cli.suite PROPERTIES TIMEOUT 2700)
  if(VSGRASP_SANITIZE)  # what the suite leaves to the normal build (test_cli.sh says)
    set_property(TEST cli.suite APPEND PROPERTY ENVIRONMENT VSGRASP_SANITIZED=1)
  endif()
  # Campaigns (`trials`, shards, merge, report): label `campaign`, left out of the sanitizer
  # stage (scripts/test.sh says why).
  add_test(NAME cli.campaign COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_campaign_cli.sh $<TARGET_FILE:vsgrasp>
           ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.campaign PROPERTIES TIMEOUT 1800 LABELS campaign)
  # Fault injection from the command line: --faults, grasp.yaml faults, the watchdog's record, bench faults.
  add_test(NAME cli.faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_faults_cli.sh $<TARGET_FILE:vsgrasp>
           ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.faults PROPERTIES TIMEOUT 600)
  # `vsgrasp session`: consecutive grasps with the online camera-arm calibration (label campaign:
  # it runs four trials, left out of the sanitizer stage as the campaigns are).
  add_test(NAME cli.session COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_session_cli.sh $<TARGET_FILE:vsgrasp>)
  set_tests_properties(cli.session PROPERTIES TIMEOUT 900 LABELS campaign)
  # A crash leaves a trace: SIGSEGV sent to a running grasp and to a campaign's trial.
  add_test(NAME cli.crash COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_crash_cli.sh $<TARGET_FILE:vsgrasp>)
  set_tests_properties(cli.crash PROPERTIES TIMEOUT 300)
  # scripts/slurm_trials.sh on a private one-node Slurm (skips without root, slurm-wlm or munge).
  add_test(NAME slurm.campaign COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.sh $<TARGET_FILE:vsgrasp>
           ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm.campaign PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS campaign)
else()
  add_test(NAME cli.nosim COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_cli_nosim.sh $<TARGET_FILE:vsgrasp>
           $<TARGET_FILE:vsgrasp-viewer> ${PROJECT_BINARY_DIR})
endif()

vsgrasp_test(test_perception
  perception/test_roi.cpp
  perception/test_surf.cpp
  perception/test_matching.cpp
  perception/test_database.cpp
  perception/test_gripper.cpp
  perception/test_filter_contract.cpp
  perception/test_perception_stages.cpp
  perception/test_junction_split.cpp
  perception/test_region_support.cpp)
target_link_libraries(test_perception PRIVATE vsgrasp_perception opencv_imgcodecs)
# The stages of the ROI pipeline are internal (perception/src/*_stages.h), tested one by one.
target_include_directories(test_perception PRIVATE ${PROJECT_SOURCE_DIR}/perception/src)


vsgrasp_test(test_drivers
  drivers/test_arm_kinematics.cpp
  drivers/test_drivers.cpp)
target_link_libraries(test_drivers PRIVATE vsgrasp_drivers)

# The Dynamixel pan-tilt: protocol, serial bus and driver against the simulated bus on a pseudo-terminal.
vsgrasp_test(test_dynamixel
  drivers/dynamixel/test_dynamixel.cpp)
target_link_libraries(test_dynamixel PRIVATE vsgrasp_dynamixel vsgrasp_clouds)
# The benchmark's figures against what the simulated bus can give: round trips no shorter
# than the wire time at its baud rate, none retried, two packets per round trip.
add_test(NAME bench.dynamixel COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_bench_dynamixel.sh $<TARGET_FILE:vsgrasp>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(bench.dynamixel PROPERTIES TIMEOUT 60)
# `vsgrasp pan-tilt` (the mount's bring-up) on the simulated bus, a missing port, bad config values.
add_test(NAME cli.pan_tilt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_pan_tilt_cli.sh $<TARGET_FILE:vsgrasp>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.pan_tilt PROPERTIES TIMEOUT 60)

vsgrasp_test(test_grasp
  grasp/test_grasp.cpp)
target_link_libraries(test_grasp PRIVATE vsgrasp_grasp)

# The simulation (drivers/sim: world, sensor models, simulated drivers) and whole
# simulated trials (grasp/experiments), in one binary: each links MuJoCo and PCL.
if(VSGRASP_WITH_SIM)
  vsgrasp_test(test_sim
    drivers/sim/test_sim_world.cpp
    drivers/sim/test_motion.cpp
    drivers/sim/test_sim_time.cpp
    drivers/sim/test_active_stereo.cpp
    grasp/experiments/test_sim_trial.cpp)
  target_link_libraries(test_sim PRIVATE vsgrasp_experiments vsgrasp_sim mujoco::mujoco)
  target_compile_definitions(test_sim PRIVATE VSGRASP_TEST_CACHE_DIR="${PROJECT_BINARY_DIR}/test-cache")
endif()

# configs/: every field's YAML comment against its loader (the range checked, a comment at all).
vsgrasp_test(test_config_comments configs/test_config_comments.cpp)
target_link_libraries(test_config_comments PRIVATE vsgrasp_grasp vsgrasp_dynamixel)
if(VSGRASP_WITH_SIM)
  target_link_libraries(test_config_comments PRIVATE vsgrasp_experiments vsgrasp_sim)
  target_compile_definitions(test_config_comments PRIVATE VSGRASP_WITH_SIM=1)
endif()
if(VSGRASP_WITH_ROS)
  target_link_libraries(test_config_comments PRIVATE vsgrasp_ros)
  target_compile_definitions(test_config_comments PRIVATE VSGRASP_WITH_ROS=1)
endif()

# The controller's blocks on hand-made inputs, and the task loop on fake drivers: no simulator.
vsgrasp_test(test_blocks
  grasp/test_blocks.cpp
  grasp/test_task_faults.cpp
  grasp/test_fault_injection.cpp
  grasp/test_judge.cpp
  grasp/test_calibration.cpp)
target_link_libraries(test_blocks PRIVATE vsgrasp_grasp)

# The run folder's writer and reader: vsgrasp_grasp only, no simulator run.
vsgrasp_test(test_run_record
  grasp/test_run_record.cpp)
target_link_libraries(test_run_record PRIVATE vsgrasp_grasp vsgrasp_rosbag2)  # reads run.mcap back
target_compile_definitions(test_run_record PRIVATE VSGRASP_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

vsgrasp_test(test_campaign
  grasp/experiments/test_campaign.cpp
  grasp/experiments/test_campaign_bad_input.cpp
  grasp/experiments/test_process_pool.cpp)
target_link_libraries(test_campaign PRIVATE vsgrasp_experiments opencv_imgcodecs)
target_compile_definitions(test_campaign PRIVATE VSGRASP_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# ROS 2 recordings (drivers/rosbag2): the MCAP container (the MCAP project's
# conformance suite when VSGRASP_DATA has it), CDR and rosbag2's SQLite storage
# (rosbag2's own test recordings), and the frame source over both.
vsgrasp_test(test_rosbag2
  drivers/rosbag2/test_mcap.cpp
  drivers/rosbag2/test_rosbag2_storage.cpp
  drivers/rosbag2/test_rosbag2_source.cpp)
target_link_libraries(test_rosbag2 PRIVATE vsgrasp_rosbag2 vsgrasp_clouds nlohmann_json::nlohmann_json opencv_imgcodecs)

# One virtual X server for the whole viewer suite (xvfb-run per command races on
# display numbers); without xvfb-run the screenshot tests skip.
add_executable(test_viewer viewer/test_viewer.cpp)
target_link_libraries(test_viewer PRIVATE vsgrasp_viewer vsgrasp_grasp opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(test_viewer PRIVATE VSGRASP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  add_test(NAME viewer.suite COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x1024x24 -noreset" $<TARGET_FILE:test_viewer>)
else()
  add_test(NAME viewer.suite COMMAND test_viewer)
endif()
set_tests_properties(viewer.suite PROPERTIES TIMEOUT 300)
target_compile_definitions(test_viewer PRIVATE VSGRASP_VIEWER_BIN="$<TARGET_FILE:vsgrasp-viewer>")
add_dependencies(test_viewer vsgrasp-viewer)

# The installed package: `cmake --install` of this build into a fresh prefix,
# a consumer project built against it (tests/install/consumer) and the
# installed tools run without env vars. Needs the whole build (install copies
# every target); the prefix lives in the build tree so ccache hits on reruns.
add_test(NAME install.consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install-test ${CMAKE_INSTALL_LIBDIR}
                 "${CMAKE_CXX_COMPILER_LAUNCHER}" "$<IF:$<BOOL:${VSGRASP_SANITIZE}>,ON,OFF>")
set_tests_properties(install.consumer PROPERTIES TIMEOUT 900)

# Every fenced ```sh block of README.md and docs/ runs as written (scripts/doc_commands.py;
# docs/testing.md, "Commands in the docs"): the normal build only, as the docs describe it.
if(VSGRASP_WITH_SIM AND NOT VSGRASP_SANITIZE)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME docs.commands
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/doc_commands.py --build ${PROJECT_BINARY_DIR}
                     --data ${VSGRASP_DATA} --timeout 240)
    set_tests_properties(docs.commands PROPERTIES TIMEOUT 900 LABELS docs)
  endif()
endif()

# No function in a library or the CLI longer than 80 lines. The top folders are
# passed whole, so files moved between their subfolders stay covered.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME style.function_lengths
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/function_lengths.py --max 80 --top 3
                   ${PROJECT_SOURCE_DIR}/clouds ${PROJECT_SOURCE_DIR}/perception ${PROJECT_SOURCE_DIR}/drivers
                   ${PROJECT_SOURCE_DIR}/grasp ${PROJECT_SOURCE_DIR}/viewer)
endif()

# The layers point one way and MuJoCo stays inside drivers/sim (docs/extending.md).
if(Python3_Interpreter_FOUND)
  add_test(NAME style.layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR})
endif()

# The tree follows .clang-format (scripts/setup.sh installs clang-format).
add_test(NAME style.format COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
# Checks of the source tree, the same in every build: scripts/test.sh runs them in
# stage 1 only (label `tree`; cli.datasets.* below too).
foreach(_t style.format style.function_lengths style.layers)
  if(TEST ${_t})
    set_tests_properties(${_t} PROPERTIES LABELS tree)
  endif()
endforeach()

# ROS 1 bags (drivers/rosbag): bags the tests write themselves, read back; the
# CLI script skips (77) when vsgrasp was built without bag support.
if(VSGRASP_WITH_ROSBAG)
  vsgrasp_test(test_rosbag drivers/rosbag/test_rosbag.cpp)
  target_link_libraries(test_rosbag PRIVATE vsgrasp_rosbag vsgrasp_clouds Ros1Bag::Ros1Bag)
endif()
add_test(NAME cli.rosbag COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_rosbag_cli.sh $<TARGET_FILE:vsgrasp> $<TARGET_FILE:vsgrasp-viewer>)
set_tests_properties(cli.rosbag PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# ROS 2 recordings (drivers/rosbag2, always built): record, read, identical ROIs across containers.
add_test(NAME cli.rosbag2 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_rosbag2_cli.sh $<TARGET_FILE:vsgrasp>
         $<TARGET_FILE:vsgrasp-viewer> ${VSGRASP_SHARED_DATA})
set_tests_properties(cli.rosbag2 PROPERTIES TIMEOUT 300)
# The ROS 1 bridge against a real rosmaster, ros-sim and vsgrasp ros (skipped without them).
add_test(NAME cli.ros COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_ros_cli.sh $<TARGET_FILE:vsgrasp>)
set_tests_properties(cli.ros PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# scripts/fetch_datasets.sh: --verify on the datasets and on a damaged copy of pcl/
# (skip, 77, without them), the fetch from local git repositories made by the test.
foreach(mode verify damaged fetch)
  add_test(NAME cli.datasets.${mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/grasp/cli/test_datasets.sh ${mode}
                   ${PROJECT_SOURCE_DIR}/scripts/fetch_datasets.sh ${VSGRASP_DATA})
  set_tests_properties(cli.datasets.${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS tree)
endforeach()

# Fuzz targets of every reader of outside data (tests/fuzz, issue 18): replayed on
# their seed corpora and past findings in every build (fuzz.replay.*); the
# libFuzzer binaries with VSGRASP_FUZZ=ON, which scripts/fuzz.sh configures (clang).
option(VSGRASP_FUZZ "Build the libFuzzer targets tests/fuzz/fuzz_* (clang; see scripts/fuzz.sh)" OFF)
add_subdirectory(fuzz)

# The longest tests first (seconds in a Release build on 2 cores): on a clean build ctest
# has no timings of its own yet, and a long test started last makes the whole run wait for it.
foreach(_t cli.suite:90 docs.commands:75 cli.campaign:60 cli.ros:35 slurm.campaign:28 viewer.suite:10 cli.faults:7 cli.crash:6
        install.consumer:6 cli.rosbag2:15 cli.rosbag:12)
  string(REPLACE ":" ";" _tc "${_t}")
  list(GET _tc 0 _name)
  list(GET _tc 1 _cost)
  if(TEST ${_name})
    set_tests_properties(${_name} PROPERTIES COST ${_cost})
  endif()
endforeach()

foreach(_suite test_clouds test_perception test_drivers test_dynamixel test_grasp test_sim test_blocks test_run_record
        test_campaign test_viewer test_rosbag test_rosbag2)
  if(TARGET ${_suite})
    vsgrasp_unity(${_suite})
  endif()
endforeach()

# Every test above that runs the CLI: the simulated world in lock-step too (see vsgrasp_test).
get_property(_vsgrasp_cli_tests DIRECTORY PROPERTY TESTS)
foreach(_t IN LISTS _vsgrasp_cli_tests)
  set_property(TEST ${_t} APPEND PROPERTY ENVIRONMENT "VSGRASP_SIM_COMPUTE=free")
endforeach()
