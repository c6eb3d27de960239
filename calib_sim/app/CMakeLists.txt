# SPDX-License-Identifier: GPL-3.0-or-later
# app/: parachute-sim -- case files (physical units), the unit conversion, observables, sweeps
# over MPI ranks and the calibration surface built from them.
add_library(parachute_sim_app)
add_library(parachute::sim_app ALIAS parachute_sim_app)
target_sources(parachute_sim_app PRIVATE src/LatticeUnits.cpp src/CaseConfig.cpp src/CaseSetup.cpp
               src/Silhouette.cpp src/SteadyState.cpp src/MeshQuality.cpp src/RunOutput.cpp src/CaseSolvers.cpp src/CaseRunner.cpp src/Sweep.cpp src/SweepStatus.cpp
               src/SurfaceBuilder.cpp src/RotatedViews.cpp)
target_include_directories(parachute_sim_app PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(parachute_sim_app
  PUBLIC parachute::surface parachute::membrane parachute::lbm parachute::coupling nlohmann_json::nlohmann_json
  PRIVATE parachute::version parachute::hdf5 tomlplusplus::tomlplusplus parachute::warnings)
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(parachute_sim_app PUBLIC OpenMP::OpenMP_CXX)
endif()

add_executable(parachute_sim src/main.cpp)
set_target_properties(parachute_sim PROPERTIES OUTPUT_NAME parachute-sim)
target_link_libraries(parachute_sim PRIVATE parachute::sim_app parachute::version CLI11::CLI11 parachute::warnings)
if(PARACHUTE_WITH_MPI AND TARGET MPI::MPI_CXX)
  target_link_libraries(parachute_sim PRIVATE MPI::MPI_CXX)
  target_compile_definitions(parachute_sim PRIVATE PARACHUTE_HAVE_MPI)
endif()

if(PARACHUTE_BUILD_TESTS)
  add_subdirectory(test)
endif()
