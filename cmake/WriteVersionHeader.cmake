# SPDX-License-Identifier: GPL-3.0-or-later
# Writes the version header from its template with the commit of the source tree as it is at
# build time, "-modified" appended when tracked sources differ from that commit (the sweeps'
# result folders do not count: a running sweep writes into them). configure_file leaves the
# header untouched when nothing changed, so an unchanged tree recompiles nothing.
# Variables: SOURCE_DIR, TEMPLATE, OUT, PROJECT_VERSION.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE PARACHUTE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE rev_failed ERROR_QUIET)
if(rev_failed OR NOT PARACHUTE_GIT_COMMIT)
  set(PARACHUTE_GIT_COMMIT "unknown")
else()
  execute_process(COMMAND git diff --quiet HEAD -- . ":(exclude)calib_sim/sweeps"
                  WORKING_DIRECTORY ${SOURCE_DIR}
                  RESULT_VARIABLE modified ERROR_QUIET)
  if(modified EQUAL 1)
    string(APPEND PARACHUTE_GIT_COMMIT "-modified")
  endif()
endif()
configure_file(${TEMPLATE} ${OUT} @ONLY)
