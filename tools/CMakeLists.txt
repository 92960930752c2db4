# Build-side parts of the tools: benchmark programs (run by tools/bench, never by CTest).
add_subdirectory(benchmarks)
