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
# tools/campaign on Dask: a LocalCluster and a scheduler with two workers as separate processes
# give the same results; a campaign resumes; bad specs are refused. Deterministic (virtual time),
# so it shares the CPUs like any test rather than waiting for both.
ufm_command_test(NAME tools_campaign
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_campaign.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/campaign
  LABELS integration TIMEOUT 600)
# tools/lcmtable.py and analyze's read_log/series on messages whose contents are known.
ufm_command_test(NAME tools_lcmtable
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_lcmtable.py $<TARGET_FILE:lcm_sample_encode>
  LABELS unit python
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
# analyze.py's measure of the fast observer (l per sample, as the controller takes it).
ufm_command_test(NAME tools_fast_observer
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_fast_observer.py ${CMAKE_BINARY_DIR}
          ${PROJECT_SOURCE_DIR}/config/ufm.ini
  LABELS unit python)
# tools/mutate.py's classification of mutants by object code (no tree is mutated).
ufm_command_test(NAME tools_mutate_classes
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_mutate.py
  LABELS unit python)
# docs/configuration.md's table of the shared sections is what the loaders accept.
ufm_command_test(NAME tools_config_ref
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_config_ref.py $<TARGET_FILE:config_ref>
          ${PROJECT_SOURCE_DIR}/config/ufm.ini ${PROJECT_SOURCE_DIR}/docs/configuration.md
  LABELS unit python)
# tools/replay: the short lockstep log kept in tests/golden/replay bit for bit (every command of
# the controller's per-cycle path: a regression test), other gains on its frames, bad logs; and
# real-time runs in virtual time (tools/vstack) with ties, preemptions, overruns, an outage, a
# restarted plant and lost frames.
ufm_command_test(NAME tools_replay_golden
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_replay.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/replay golden
  LABELS controller python)
ufm_command_test(NAME tools_replay_vstack
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_replay.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/replay vstack
  LABELS integration TIMEOUT 300)
# The demo's four lockstep runs (two processes, the recorder) replayed: alone, as the lockstep
# test, so that the recorder keeps up.
ufm_command_test(NAME integration_replay_demo
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_replay.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/replay demo
  LABELS integration NETNS TIMEOUT 600)
ufm_test_alone(integration_replay_demo)
