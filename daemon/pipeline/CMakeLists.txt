# SPDX-License-Identifier: GPL-3.0-or-later
# The measurement pipeline: ring -> background -> segmentation -> tracking -> per-cell results.
add_library(parachute_pipeline)
add_library(parachute::pipeline ALIAS parachute_pipeline)
target_sources(parachute_pipeline PRIVATE
  src/PipelineConfig.cpp
  src/MedianBackground.cpp
  src/Segmenter.cpp
  src/detail/ThresholdBits.cpp
  src/detail/SmallSelect.cpp
  src/ChannelGeometry.cpp
  src/Tracker.cpp
  src/CellAggregator.cpp
  src/FrameRing.cpp
  src/Pipeline.cpp
  src/ShapeCorrection.cpp)  # pixelation/blur correction, applied by CellAggregator (issue 3)
target_include_directories(parachute_pipeline PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(parachute_pipeline
  PUBLIC parachute::camera_api parachute::results parachute::surface
  PRIVATE parachute::spsc nlohmann_json::nlohmann_json Threads::Threads parachute::warnings)

if(PARACHUTE_BUILD_TESTS)
  add_executable(parachute_pipeline_test
    test/PipelineConfigTest.cpp
    test/ShapeMeasurementTest.cpp
    test/SegmenterTest.cpp
    test/SegmenterReferenceTest.cpp
    test/MedianBackgroundTest.cpp
    test/ChannelGeometryTest.cpp
    test/TrackerTest.cpp
    test/CellAggregatorTest.cpp
    test/FrameRingTest.cpp
    test/PipelineTest.cpp)
  target_link_libraries(parachute_pipeline_test PRIVATE parachute::pipeline parachute::spsc
    ${OpenCV_LIBS} GTest::gtest_main Threads::Threads parachute::warnings)
  target_include_directories(parachute_pipeline_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_include_directories(parachute_pipeline_test PRIVATE src)  # detail/ kernels, tested directly
  gtest_discover_tests(parachute_pipeline_test)

  # End to end on the synthetic camera, once that backend is part of the build.
  if(TARGET parachute::camera_synthetic)
    add_executable(parachute_pipeline_synthetic_test test/SyntheticRunTest.cpp)
    target_link_libraries(parachute_pipeline_synthetic_test PRIVATE parachute::pipeline parachute::camera_synthetic
                          GTest::gtest_main parachute::warnings)
    gtest_discover_tests(parachute_pipeline_synthetic_test)
  endif()
endif()

# A quick cost measurement of the stages (not a test, not installed): see bench/PipelineCost.cpp.
add_executable(parachute_pipeline_cost bench/PipelineCost.cpp)
target_link_libraries(parachute_pipeline_cost PRIVATE parachute::pipeline parachute::warnings)
if(TARGET parachute::camera_synthetic)
  target_link_libraries(parachute_pipeline_cost PRIVATE parachute::camera_synthetic)
  target_compile_definitions(parachute_pipeline_cost PRIVATE PARACHUTE_COST_WITH_SYNTHETIC=1)
endif()
