# The control library (pure C11: no clocks, no I/O, no allocation) and, later, the fixed-rate
# controller process that schedules it.
