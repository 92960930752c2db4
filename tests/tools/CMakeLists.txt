# The Python tools' own computations, on inputs whose answers are known.
ufm_command_test(NAME tools_vibration_metrics
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_vibration.py
  LABELS unit
  TIMEOUT 120)
