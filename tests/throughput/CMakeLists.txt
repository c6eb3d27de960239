# SPDX-License-Identifier: GPL-3.0-or-later
# Paced runs drop no frame and the counters add up (issue 4); the benchmark refuses bad workloads;
# the median background at 10 and 40 cells in view (CrowdingTest).
# Not timing tests: they assert counts, never speeds.
add_executable(parachute_throughput_test PacedRunTest.cpp BenchInputTest.cpp StageHandoffTest.cpp CrowdingTest.cpp)
target_link_libraries(parachute_throughput_test PRIVATE parachute::bench parachute::pipeline
  parachute::camera_synthetic parachute::surface GTest::gtest_main Threads::Threads parachute::warnings)
gtest_discover_tests(parachute_throughput_test)
