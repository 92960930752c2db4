# Shared start-up code of both processes: configuration loading and validation.
add_library(ufm_common STATIC src/config.c src/arm_config.c src/scenario.c src/rt.c src/ring.c)
ufm_target_defaults(ufm_common)
target_include_directories(ufm_common PUBLIC include ${PROJECT_SOURCE_DIR}/model/include)
find_package(Threads REQUIRED)
target_link_libraries(ufm_common PUBLIC PkgConfig::INIH m Threads::Threads)
set_target_properties(ufm_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Telemetry: ring + LCM publisher thread, shared by both processes.
add_library(ufm_telemetry STATIC src/telemetry.c)
ufm_target_defaults(ufm_telemetry)
target_link_libraries(ufm_telemetry PUBLIC ufm_common ufm_protocol ufm_lcmtypes PkgConfig::LCM)
set_target_properties(ufm_telemetry PROPERTIES POSITION_INDEPENDENT_CODE ON)
