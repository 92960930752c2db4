# Short functions where behaviour is decided: none over 80 lines in the control library and the
# process code, the common code and the protocol (lizard counts from signature to closing brace;
# generated code lives elsewhere), and the controller's step an orchestrator under 60.
ufm_command_test(NAME lint_function_length
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py ${PROJECT_SOURCE_DIR}
  LABELS unit python
  TIMEOUT 120)
