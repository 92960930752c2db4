# The control library (pure C11: no clocks, no I/O, no allocation) and the fixed-rate
# controller process that schedules it (app/).
add_library(ufm_ctl STATIC src/ctl.c src/guard.c src/predictor.c src/observer.c src/laws.c src/fast.c src/fast_mode.c
            src/surface.c src/hosm.c src/sta.c src/params.c src/echo.c src/core.c src/supervisor.c)
ufm_target_defaults(ufm_ctl)
target_include_directories(ufm_ctl PUBLIC include)
target_link_libraries(ufm_ctl PUBLIC ufm_model m)
set_target_properties(ufm_ctl PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Step cost per law (tools/bench runs it; never a CTest test).
add_executable(bench_ctl_step bench/bench_ctl_step.c)
ufm_target_defaults(bench_ctl_step)
target_link_libraries(bench_ctl_step PRIVATE ufm_ctl)
ufm_add_bench(bench_ctl_step)
add_subdirectory(app)
