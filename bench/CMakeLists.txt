# Benchmarks (Google Benchmark), not timed tests: `./run.sh bench` builds them
# in Release and runs every build-release/bench/*_benchmark.
function(brushlab_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE benchmark::benchmark)
endfunction()

# One default sheet photo (24 MP) of the virtual robot, on one core.
brushlab_add_benchmark(render_benchmark render_benchmark.cc)
target_link_libraries(render_benchmark PRIVATE brushlab_acquisition ${OpenCV_LIBS})
