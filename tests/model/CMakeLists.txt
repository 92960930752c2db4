# Tests of the shared model library (model/): physics checks, each printing the figures it compares.
foreach(t modes energy appendix mass statics hydro carrier slow tip)
  ufm_check_test(NAME test_model_${t} SOURCES test_model_${t}.c LIBS ufm_model LABELS plant)
endforeach()
ufm_check_test(NAME test_reference SOURCES test_reference.c LIBS ufm_model LABELS unit)

# The committed generated code equals a fresh run of the derivation (50-110 s in the suite).
ufm_command_test(NAME test_model_codegen
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_codegen.py
          ${UFM_MODEL_DERIVE_SCRIPT} ${UFM_MODEL_GENERATED_DIR}
  LABELS unit python
  TIMEOUT 600)
