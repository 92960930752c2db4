# The clock loops run on (ufm/clock.h): the real one, or a virtual one in tests. The protocol's
# receive path stamps frames with it, so it is a library of its own below both.
add_library(ufm_clock STATIC src/clock.c)
ufm_target_defaults(ufm_clock)
target_include_directories(ufm_clock PUBLIC include)
set_target_properties(ufm_clock PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Shared start-up code of both processes: configuration loading and validation.
add_library(ufm_common STATIC src/config.c src/arm_config.c src/scenario.c src/rt.c src/ring.c)
ufm_target_defaults(ufm_common)
target_include_directories(ufm_common PUBLIC include)
find_package(Threads REQUIRED)
target_link_libraries(ufm_common PUBLIC ufm_clock ufm_model PkgConfig::INIH m Threads::Threads)
set_target_properties(ufm_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Telemetry: ring + LCM publisher thread, and what both nodes share (ufm/node.h).
add_library(ufm_telemetry STATIC src/telemetry.c src/node.c)
ufm_target_defaults(ufm_telemetry)
target_link_libraries(ufm_telemetry PUBLIC ufm_common ufm_protocol ufm_lcmtypes PkgConfig::LCM)
set_target_properties(ufm_telemetry PROPERTIES POSITION_INDEPENDENT_CODE ON)
