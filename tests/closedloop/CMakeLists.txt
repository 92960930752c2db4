# The four laws in process against the AMM plant (tools/closedloop: same core as the controller).
ufm_command_test(NAME closed_loop_amm
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_closed_loop.py $<TARGET_FILE:closedloop>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/out
  LABELS controller plant TIMEOUT 300)
