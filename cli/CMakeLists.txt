add_executable(brushlab
  main.cc
  dataset_commands.cc
  demo_command.cc
  acquire_commands.cc
  model_commands.cc
  robot_commands.cc
  robot_evaluate_command.cc
  robot_sim_command.cc
  stop_on_signals.cc
  calibrate_commands.cc
  calibrate_benchmark.cc
  camera_commands.cc
  review_command.cc
  plan_commands.cc
  plan_evaluate_command.cc
  plan_offset_command.cc
  planner_options.cc
  assess_command.cc
  refine_command.cc
  refinement_options.cc

  report_commands.cc)
target_link_libraries(brushlab PRIVATE
  brushlab_datasets brushlab_virtual_robot brushlab_calibration brushlab_calibration_benchmark brushlab_modeling
  brushlab_planner brushlab_reports CLI11::CLI11 ${OpenCV_LIBS})
target_link_libraries(brushlab PRIVATE brushlab_review)
