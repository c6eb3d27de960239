# SPDX-License-Identifier: GPL-3.0-or-later
# bench/: parachute_sim_bench, MLUPS of the fluid step (fast vs reference kernel) and of the
# coupled solver on the rbc_duct domain of a case file (default: the shipped rbc_duct.toml),
# 1 and 2 OpenMP threads.
if(PARACHUTE_BUILD_BENCHMARKS)
  add_executable(parachute_sim_bench src/SimBench.cpp)
  target_link_libraries(parachute_sim_bench PRIVATE parachute::sim_app parachute::warnings)
  target_compile_definitions(parachute_sim_bench PRIVATE
    PARACHUTE_SHIPPED_DUCT_CASE="${PROJECT_SOURCE_DIR}/calib_sim/cases/rbc_duct.toml")
endif()

# Smoke tests (not timings): the bench builds and steps the case it reads, and refuses a bad key.
if(PARACHUTE_BUILD_BENCHMARKS AND PARACHUTE_BUILD_TESTS)
  add_test(NAME parachute_sim_bench.TimesTheCaseItReads
           COMMAND parachute_sim_bench --across 12 --mesh 642 --seconds 0.05 --threads 1)
  set_tests_properties(parachute_sim_bench.TimesTheCaseItReads PROPERTIES
                       PASS_REGULAR_EXPRESSION "resolution 12 across H  mesh 642 nodes.*coupled \\(IB\\).*membrane healthy.*fast / reference =")
  add_test(NAME parachute_sim_bench.RefusesAnUnknownCaseKey COMMAND parachute_sim_bench --set capilary_number=1)
  set_tests_properties(parachute_sim_bench.RefusesAnUnknownCaseKey PROPERTIES
                       PASS_REGULAR_EXPRESSION "unknown key 'capilary_number'")
endif()
