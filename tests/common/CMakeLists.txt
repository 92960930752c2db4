ufm_check_test(NAME test_config SOURCES test_config.c LIBS ufm_common LABELS unit faults)
target_include_directories(test_config PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures)
target_compile_definitions(test_config PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")

ufm_check_test(NAME test_scenario SOURCES test_scenario.c LIBS ufm_common LABELS unit)
target_compile_definitions(test_scenario PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")

ufm_check_test(NAME test_rt SOURCES test_rt.c LIBS ufm_common LABELS unit timing)
# The ring on one thread, exactly (test_rt runs it across two).
ufm_check_test(NAME test_ring SOURCES test_ring.c LIBS ufm_common LABELS unit)

# LCM traffic of tests stays in a private network namespace (tools/netns-run).
ufm_check_test(NAME test_telemetry SOURCES test_telemetry.c LIBS ufm_telemetry LABELS unit NETNS)

# lcm-logger, as the stack runs it, loses nothing while it is descheduled (SIGSTOP 3 x 0.3 s).
ufm_command_test(NAME logger_stall
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_logger_stall.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/logger_stall
  LABELS faults integration NETNS TIMEOUT 120
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
