# Unity builds for the targets with many translation units that each compile the
# same heavy headers again: the command-line tool (28 files, each with CLI11 --
# 2.8 s of gcc -O3 for `#include <CLI/CLI.hpp>` alone --, nlohmann/json, Eigen,
# OpenCV and PCL's point types) and the test suites (gtest on top). A precompiled
# header saved only ~20 % of such a file (cmd_bench_faults.cpp: 9.2 -> 7.5 CPU s,
# and a 423 MB .gch), because most of the cost is code generation for the headers'
# inline functions, which a unity build does once per batch. Batches of
# VSGRASP_UNITY_BATCH files keep both cores busy. VSGRASP_UNITY=OFF compiles file
# by file (each file includes what it uses and keeps its helpers in its own
# namespace, so both ways build).
option(VSGRASP_UNITY "Unity builds of the CLI and the test suites" ON)
set(VSGRASP_UNITY_BATCH 8 CACHE STRING "Files per unity translation unit (VSGRASP_UNITY)")
# Every target a unity build, the libraries too: for a build made once and not
# edited, CI's sanitizer stage (scripts/test.sh), where the libraries' PCL-heavy
# files then cost a third less compiler time (perception under ASan: 100 -> 67 CPU s).
# The libraries stay file by file otherwise, so that editing one recompiles one.
# Two files of one library must then not define the same name in their anonymous
# namespaces (gcc says "conflicting declaration" or "ambiguating new declaration").
option(VSGRASP_UNITY_ALL "Unity builds of every target (CI's sanitizer stage)" OFF)
if(VSGRASP_UNITY_ALL)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE ${VSGRASP_UNITY_BATCH})
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
endif()

function(vsgrasp_unity target)
  if(VSGRASP_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${VSGRASP_UNITY_BATCH})
    # Inside a unity file each source is an included file, and gcc then warns about a
    # test fixture in an anonymous namespace that a TEST_F derives from.
    target_compile_options(${target} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
  endif()
endfunction()
