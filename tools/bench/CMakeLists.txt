# SPDX-License-Identifier: GPL-3.0-or-later
# parachute-bench-pipeline: throughput and latency of the full daemon pipeline (issue 4).
# parachute_bench: the pieces (memory camera, workload, OpenCV reference, one pipeline run),
# shared with tests/throughput.
add_library(parachute_bench)
add_library(parachute::bench ALIAS parachute_bench)
target_sources(parachute_bench PRIVATE
  src/MemoryCamera.cpp src/Workload.cpp src/ReferencePipeline.cpp src/PipelineRun.cpp)
target_include_directories(parachute_bench PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(parachute_bench SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(parachute_bench
  PUBLIC parachute::camera_api parachute::results parachute::surface parachute::camera_synthetic ${OpenCV_LIBS}
  PRIVATE parachute::pipeline parachute::sinks Threads::Threads parachute::warnings)

add_executable(parachute-bench-pipeline src/BenchPipeline.cpp)
target_link_libraries(parachute-bench-pipeline PRIVATE parachute::bench CLI11::CLI11
  nlohmann_json::nlohmann_json parachute::warnings)

# The analysis stages alone, one thread: profiling (callgrind) and bit-identity dumps of the
# segmentation (issue 4). Not a figure of the issue; see docs/performance.md.
add_executable(parachute-bench-segment src/BenchSegment.cpp)
target_link_libraries(parachute-bench-segment PRIVATE parachute::bench parachute::pipeline CLI11::CLI11
  parachute::warnings)
