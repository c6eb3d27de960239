# SPDX-License-Identifier: GPL-3.0-or-later
add_executable(parachute-surface src/main.cpp)
target_link_libraries(parachute-surface PRIVATE parachute::surface CLI11::CLI11 parachute::warnings)
install(TARGETS parachute-surface)

if(PARACHUTE_BUILD_TESTS)
  add_test(NAME parachute_surface.GridTabulatesWhatQueryAnswers
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test/grid_test.sh $<TARGET_FILE:parachute-surface>
                   ${CMAKE_CURRENT_BINARY_DIR}/grid_test)
endif()
