# The controller process: schedules the pure control library, owns time, CAN and telemetry.
# ufm_ctl_config loads its configuration file (shared with the in-process closed loop in tools/).
add_library(ufm_ctl_config STATIC ctl_config.c)
ufm_target_defaults(ufm_ctl_config)
target_include_directories(ufm_ctl_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ufm_ctl_config PUBLIC ufm_ctl ufm_model ufm_common PkgConfig::INIH)

# The node: a cycle of the controller process on a given bus, telemetry and clock (ctl_node.h).
add_library(ufm_ctl_node STATIC ctl_node.c)
ufm_target_defaults(ufm_ctl_node)
target_include_directories(ufm_ctl_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ufm_ctl_node PUBLIC ufm_ctl_config ufm_protocol ufm_telemetry)

add_executable(ufm_controller controller_main.c)
ufm_target_defaults(ufm_controller)
target_link_libraries(ufm_controller PRIVATE ufm_ctl_node)
