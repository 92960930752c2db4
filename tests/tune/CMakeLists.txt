# tools/tune.py: a quick tuning run (AMM plant, one seed, a handful of candidates) into a copy of
# the configuration, which must still load, a well-formed search record, and the INI line editor.
ufm_command_test(NAME tune_quick
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_tune.py $<TARGET_FILE:closedloop>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/out
  LABELS controller TIMEOUT 600)
