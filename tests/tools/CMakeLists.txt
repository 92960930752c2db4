# The Python tools' own computations, on inputs whose answers are known.
ufm_command_test(NAME tools_vibration_metrics
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_vibration.py
  LABELS unit python
  TIMEOUT 120)
ufm_command_test(NAME tools_ini_set
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_ini_set.py ${PROJECT_SOURCE_DIR}/config/ufm.ini
  LABELS unit python)
ufm_command_test(NAME tools_mode_shapes
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_mode_shapes.py $<TARGET_FILE:mode_shapes>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini
  LABELS unit plant)
