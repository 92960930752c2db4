ufm_check_test(NAME test_lcmtypes SOURCES test_lcmtypes.c LIBS ufm_lcmtypes LABELS unit)

# C and Python code generated from the same .lcm must agree byte for byte.
add_executable(lcm_sample_encode lcm_sample_encode.c)
ufm_target_defaults(lcm_sample_encode)
target_link_libraries(lcm_sample_encode PRIVATE ufm_lcmtypes)
ufm_command_test(NAME test_lcmtypes_python
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_lcmtypes_python.py $<TARGET_FILE:lcm_sample_encode>
  LABELS unit
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")

# Every type, field by field: the Python types' encoding decoded by the C types.
add_executable(lcm_fields lcm_fields.c)
ufm_target_defaults(lcm_fields)
target_link_libraries(lcm_fields PRIVATE ufm_lcmtypes)
ufm_command_test(NAME test_lcmtypes_fields
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_lcmtypes_fields.py $<TARGET_FILE:lcm_fields>
  LABELS unit
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
