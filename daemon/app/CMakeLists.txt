# SPDX-License-Identifier: GPL-3.0-or-later
# parachuted: configuration (TOML + command line) -> camera + surface + pipeline + sinks.
if(NOT TARGET parachute_pipeline)
  message(STATUS "parachuted skipped: daemon/pipeline is not there yet")
  return()
endif()

add_library(parachute_daemon_config)
add_library(parachute::daemon_config ALIAS parachute_daemon_config)
target_sources(parachute_daemon_config PRIVATE src/DaemonConfig.cpp)
target_include_directories(parachute_daemon_config PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(parachute_daemon_config
  PUBLIC parachute::pipeline parachute::camera_api
  PRIVATE tomlplusplus::tomlplusplus parachute::warnings)

if(TARGET parachute_cameras)
  add_executable(parachuted src/main.cpp)
  target_link_libraries(parachuted PRIVATE
    parachute::daemon_config parachute::pipeline parachute::cameras parachute::sinks parachute::surface
    parachute::version CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads parachute::warnings)
  target_compile_definitions(parachuted PRIVATE PARACHUTE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  install(TARGETS parachuted RUNTIME DESTINATION bin)
  install(FILES parachuted.toml DESTINATION share/parachute)
  # The shipped calibration surface, where the daemon's dataDirs() looks for "default".
  install(FILES ${PROJECT_SOURCE_DIR}/data/surfaces/default.h5 ${PROJECT_SOURCE_DIR}/data/surfaces/default.shape-correction.json
          DESTINATION share/parachute/surfaces OPTIONAL)
else()
  message(STATUS "parachuted skipped: camera factory (parachute::cameras) is not there yet")
endif()

if(PARACHUTE_BUILD_TESTS)
  add_executable(parachute_daemon_config_test test/DaemonConfigTest.cpp)
  target_link_libraries(parachute_daemon_config_test PRIVATE parachute::daemon_config GTest::gtest_main
                        parachute::warnings)
  target_compile_definitions(parachute_daemon_config_test PRIVATE
    PARACHUTE_DEFAULT_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/parachuted.toml")
  gtest_discover_tests(parachute_daemon_config_test)

  # tools/ is configured after daemon/: refer to parachute-watch by name (generator expression).
  if(TARGET parachuted AND EXISTS ${PROJECT_SOURCE_DIR}/tools/watch/CMakeLists.txt)
    add_executable(parachuted_process_test test/ParachutedProcessTest.cpp)
    target_link_libraries(parachuted_process_test PRIVATE parachute::sinks PkgConfig::LCM GTest::gtest_main
                          parachute::warnings)
    target_compile_definitions(parachuted_process_test PRIVATE
      PARACHUTED_EXE="$<TARGET_FILE:parachuted>"
      PARACHUTE_WATCH_EXE="$<TARGET_FILE:parachute_watch>")
    add_dependencies(parachuted_process_test parachuted parachute_watch)
    gtest_discover_tests(parachuted_process_test PROPERTIES LABELS "process")
  endif()
endif()
