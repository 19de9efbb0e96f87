# Benchmarks (Google Benchmark), not timed tests: `./run.sh bench` builds them
# in Release and runs every build-release/bench/*_benchmark.
function(brushlab_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark)
endfunction()

# One default sheet photo (24 MP) of the virtual robot, on one core.
brushlab_add_benchmark(render_benchmark render_benchmark.cc)
target_link_libraries(render_benchmark PRIVATE brushlab_virtual_robot ${OpenCV_LIBS})

# The footprint model: fit one session, evaluate 1,000,000 points, 5-fold
# cross-validation over orders, robust fit, reading session files.
brushlab_add_benchmark(modeling_benchmark modeling_benchmark.cc)
target_link_libraries(modeling_benchmark PRIVATE brushlab_modeling brushlab_test_synthetic)

# The planner: one character (both stages), the simulation of one, and
# every character of hanzi-writer-data (--benchmark_filter=PlanAll).
brushlab_add_benchmark(planner_benchmark planner_benchmark.cc)
target_link_libraries(planner_benchmark PRIVATE brushlab_planner brushlab_test_synthetic)
