# SPDX-License-Identifier: GPL-3.0-or-later
add_executable(parachute_sim_app_test LatticeUnitsTest.cpp CaseConfigTest.cpp SilhouetteTest.cpp
               SteadyStateTest.cpp MeshQualityTest.cpp RunOutputTest.cpp SweepTest.cpp SurfaceBuilderTest.cpp
               CaseSolversTest.cpp SweepStatusTest.cpp)
target_link_libraries(parachute_sim_app_test PRIVATE parachute::sim_app parachute::hdf5 parachute::warnings
                      GTest::gtest_main)
target_compile_definitions(parachute_sim_app_test PRIVATE
  PARACHUTE_CASES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../cases"
  PARACHUTE_SWEEPS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../sweeps"
  PARACHUTE_APP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(parachute_sim_app_test DISCOVERY_TIMEOUT 30)

# The command line: bad input gives a one-line error naming the key.
add_test(NAME parachute_sim.ReportsAMisspeltKeyWithASuggestion
         COMMAND parachute_sim describe ${CMAKE_CURRENT_SOURCE_DIR}/data/typo_case.toml)
set_tests_properties(parachute_sim.ReportsAMisspeltKeyWithASuggestion PROPERTIES
                     PASS_REGULAR_EXPRESSION "unknown key 'membrane.lw' at line 7 \\(did you mean 'membrane.law'\\?\\)")

# A sweep killed with SIGKILL part-way through a case goes on from the case's progress shape.
add_test(NAME parachute_sim.AKilledSweepResumesItsCaseFromTheProgressShape
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume_test.sh $<TARGET_FILE:parachute_sim>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny_sweep.toml ${CMAKE_CURRENT_BINARY_DIR}/kill_resume)
set_tests_properties(parachute_sim.AKilledSweepResumesItsCaseFromTheProgressShape PROPERTIES TIMEOUT 180)

# Two ranks under mpirun share the tiny sweep (one size column each). We run as root in CI
# containers, hence --allow-run-as-root.
find_program(PARACHUTE_MPIRUN NAMES mpirun mpiexec)
if(PARACHUTE_WITH_MPI AND PARACHUTE_MPIRUN)
  add_test(NAME parachute_sim.MpiRanksShareTheSweep
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mpi_sweep_test.sh ${PARACHUTE_MPIRUN} $<TARGET_FILE:parachute_sim>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny_sweep.toml ${CMAKE_CURRENT_BINARY_DIR}/mpi_sweep)
  set_tests_properties(parachute_sim.MpiRanksShareTheSweep PROPERTIES LABELS mpi TIMEOUT 120
                       FIXTURES_SETUP tiny_mpi_sweep)
  # The sweep's figures from that sweep (skipped without matplotlib).
  add_test(NAME parachute_sim.PlotSweepDrawsTheFiguresOfASweep
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/plot_sweep_test.sh ${CMAKE_CURRENT_SOURCE_DIR}/../scripts/plot_sweep.py
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi_sweep ${CMAKE_CURRENT_BINARY_DIR}/plot_sweep
                   $<$<TARGET_EXISTS:parachute-surface>:$<TARGET_FILE:parachute-surface>>)
  set_tests_properties(parachute_sim.PlotSweepDrawsTheFiguresOfASweep PROPERTIES
                       FIXTURES_REQUIRED tiny_mpi_sweep SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

# ship_surface.sh refuses an unfinished sweep and leaves the file it would replace alone.
add_test(NAME parachute_sim.ShipSurfaceRefusesAnUnfinishedSweep
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ship_surface_test.sh ${CMAKE_CURRENT_SOURCE_DIR}/../scripts/ship_surface.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/../../sweeps/default ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/ship_surface)
# ... and ships a finished one: a 4 x 2 block of the committed sweep's steady cases, shipped with
# its shape correction (and figures, with matplotlib) into the build folder. Skipped (77) in a
# build without the tools (the last argument says whether they are built).
add_test(NAME parachute_sim.ShipSurfaceShipsAFinishedSweepWithItsShapeCorrection
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/ship_surface_success_test.sh ${CMAKE_CURRENT_SOURCE_DIR}/../scripts/ship_surface.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/../../sweeps/default ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/ship_surface_ok
                 $<AND:$<TARGET_EXISTS:parachute-surface>,$<TARGET_EXISTS:parachute-bench-accuracy>>)
set_tests_properties(parachute_sim.ShipSurfaceShipsAFinishedSweepWithItsShapeCorrection PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 300)

# run_sweep.sh, the shipped sweep's start: its flags, and the tiny sweep run through it on one rank.
add_test(NAME parachute_sim.RunSweepStartsTheSweepWithTheFlagsThatDefineIt
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_sweep_test.sh ${CMAKE_CURRENT_SOURCE_DIR}/../scripts/run_sweep.sh
                 ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny_sweep.toml ${CMAKE_CURRENT_BINARY_DIR}/run_sweep)
set_tests_properties(parachute_sim.RunSweepStartsTheSweepWithTheFlagsThatDefineIt PROPERTIES TIMEOUT 300)

# Validation (label validation): re-simulation of two shipped surface nodes (minutes) and the
# rbc_duct resolution/mesh convergence (hours).
add_executable(parachute_sim_app_validation ResimulationValidation.cpp ConvergenceValidation.cpp)
target_link_libraries(parachute_sim_app_validation PRIVATE parachute::sim_app parachute::warnings GTest::gtest_main)
target_compile_definitions(parachute_sim_app_validation PRIVATE
  PARACHUTE_CASES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../cases"
  PARACHUTE_SHIPPED_SURFACE="${PROJECT_SOURCE_DIR}/data/surfaces/default.h5")
gtest_discover_tests(parachute_sim_app_validation PROPERTIES LABELS validation TIMEOUT 86400 DISCOVERY_TIMEOUT 30)
