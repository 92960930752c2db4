# The LCM message definitions; C, Python and Java are generated from them at build time.
ufm_lcm_types(TARGET ufm_lcmtypes PACKAGE ufm
  FILES header_t.lcm loop_timing_t.lcm ctrl_state_t.lcm plant_truth_t.lcm bus_stats_t.lcm
        event_t.lcm)
set(UFM_LCM_PYTHONPATH ${UFM_LCM_PYTHONPATH} CACHE INTERNAL "generated Python LCM types")
if(UFM_LCM_JAR)
  set(UFM_LCM_JAR ${UFM_LCM_JAR} CACHE INTERNAL "jar of the generated Java LCM types")
endif()
