# Benchmarks: built with the project, run by hand (figures go in README).
add_executable(bench_exchange_cost ${CMAKE_CURRENT_SOURCE_DIR}/exchange_cost.c)
target_link_libraries(bench_exchange_cost PRIVATE pyctrl)
add_executable(bench_soak ${CMAKE_CURRENT_SOURCE_DIR}/soak.c)
target_link_libraries(bench_soak PRIVATE pyctrl)
