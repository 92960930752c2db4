# The four laws in process against the AMM plant (tools/closedloop: same core as the controller).
ufm_command_test(NAME closed_loop_amm
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_closed_loop.py $<TARGET_FILE:closedloop>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/out
  LABELS controller plant TIMEOUT 300)

ufm_check_test(NAME test_gauges SOURCES test_gauges.c LIBS ufm_ctl_config ufm_plant LABELS plant controller)
target_compile_definitions(test_gauges PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(test_gauges PROPERTIES LINKER_LANGUAGE CXX)

# Lost sensor samples: the controller's core predicts through them (tools/closedloop --loss).
ufm_command_test(NAME closed_loop_sensor_loss
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_frame_loss.py $<TARGET_FILE:closedloop>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/sensor_loss sensors
  LABELS controller faults TIMEOUT 300)
# Lost torque commands: the plant's echo tells the observer (tools/closedloop --cmd-loss).
ufm_command_test(NAME closed_loop_command_loss
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_frame_loss.py $<TARGET_FILE:closedloop>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/command_loss commands
  LABELS controller faults TIMEOUT 300)
# Late frames on both sides: the observer follows the samples' time (tools/closedloop --jitter).
ufm_command_test(NAME closed_loop_jitter
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_frame_loss.py $<TARGET_FILE:closedloop>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/jitter jitter
  LABELS controller faults TIMEOUT 300)
