# Fuzz targets (issue 18): one per reader of outside data, each a
# LLVMFuzzerTestOneInput in fuzz_NAME.cpp; seed corpora in corpus/NAME/, the
# inputs of past findings in regressions/NAME/.
#
# VSGRASP_FUZZ=ON (clang, the project built with -fsanitize=fuzzer-no-link,
# address,undefined; scripts/fuzz.sh does all of it): fuzz_NAME, a libFuzzer
# binary. In every build with tests: replay_NAME runs the same function on the
# seed corpus and the regressions, as ctest fuzz.replay.NAME (no clang needed).

function(vsgrasp_fuzz_target name)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(VSGRASP_FUZZ)
    add_executable(fuzz_${name} ${src})
    target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(fuzz_${name} PRIVATE VSGRASP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
                                                    VSGRASP_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}/tests")
  endif()
  add_executable(replay_${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
  target_link_libraries(replay_${name} PRIVATE ${ARGN})
  target_compile_definitions(replay_${name} PRIVATE VSGRASP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
                                                   VSGRASP_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}/tests")
  add_test(NAME fuzz.replay.${name} COMMAND replay_${name} ${inputs})
  set_tests_properties(fuzz.replay.${name} PROPERTIES TIMEOUT 120)
endfunction()

vsgrasp_fuzz_target(pcd vsgrasp_clouds)
vsgrasp_fuzz_target(campaign vsgrasp_experiments)
vsgrasp_fuzz_target(yaml vsgrasp_grasp vsgrasp_perception vsgrasp_clouds vsgrasp_dynamixel)
vsgrasp_fuzz_target(refdb vsgrasp_perception)
vsgrasp_fuzz_target(tum vsgrasp_clouds)
vsgrasp_fuzz_target(pngpair vsgrasp_clouds)
vsgrasp_fuzz_target(run vsgrasp_grasp)
vsgrasp_fuzz_target(mcap vsgrasp_rosbag2 vsgrasp_clouds)
vsgrasp_fuzz_target(db3 vsgrasp_rosbag2 vsgrasp_clouds)
if(VSGRASP_WITH_ROSBAG)
  vsgrasp_fuzz_target(bag vsgrasp_rosbag vsgrasp_clouds)
endif()

# Writes the generated seeds (PCDs in PCL's three encodings, reference databases,
# a camera_info.yaml, PNG pairs) into a corpus folder: make_fuzz_seeds tests/fuzz/corpus.
add_executable(make_fuzz_seeds make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE vsgrasp_perception vsgrasp_clouds ${PCL_IO_LIBRARIES})
if(VSGRASP_WITH_ROSBAG)  # bag seeds (fuzz_bag) need the ROS message types
  target_link_libraries(make_fuzz_seeds PRIVATE vsgrasp_rosbag Ros1Bag::Ros1Bag)
  target_compile_definitions(make_fuzz_seeds PRIVATE VSGRASP_WITH_ROSBAG)
endif()
