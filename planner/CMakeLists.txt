# Character input, medial axes, trajectory search, robot program, simulation.
brushlab_add_library(NAME planner
  SRCS
    assessment.cc
    assessment_evaluation.cc
    assessment_file.cc
    character.cc
    evaluation.cc
    footprint_curve.cc
    glyph_image.cc
    image_input.cc
    medial_axis.cc
    offset_evaluation.cc
    plan_file.cc
    plan_job.cc
    plan_program.cc
    plan_refinement.cc
    plan_writing.cc
    thinning.cc
    link_evaluation.cc
    simulation.cc
    trajectory.cc
    width_response.cc
  PUBLIC_LINK_LIBS brushlab_modeling brushlab_virtual_robot brushlab_imaging brushlab_calibration
  PRIVATE_LINK_LIBS brushlab_calibration_benchmark ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
# The default data folder: the source tree's node_modules (tools/setup).
target_compile_definitions(brushlab_planner PRIVATE BRUSHLAB_SOURCE_TREE="${PROJECT_SOURCE_DIR}")

brushlab_add_test(NAME planner/character_test SRCS character_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/width_response_test SRCS width_response_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/medial_axis_test SRCS medial_axis_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/plan_file_test SRCS plan_file_test.cc
  LINK_LIBS brushlab_planner brushlab_hdf5 brushlab_test_hdf5)
# The plan written by the virtual robot over loopback.
brushlab_add_test(NAME planner/plan_writing_test SRCS plan_writing_test.cc
  LINK_LIBS brushlab_planner)
# The program read back by LinuxCNC's rs274 (Debian linuxcnc-uspace).
brushlab_add_test(NAME planner/plan_program_test SRCS plan_program_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/footprint_curve_test SRCS footprint_curve_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/simulation_test SRCS simulation_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/trajectory_test SRCS trajectory_test.cc
  LINK_LIBS brushlab_planner brushlab_test_synthetic)
brushlab_add_test(NAME planner/thinning_test SRCS thinning_test.cc
  LINK_LIBS brushlab_planner ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
brushlab_add_test(NAME planner/image_input_test SRCS image_input_test.cc
  LINK_LIBS brushlab_planner ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
brushlab_add_test(NAME planner/glyph_image_test SRCS glyph_image_test.cc
  LINK_LIBS brushlab_planner)
brushlab_add_test(NAME planner/evaluation_test SRCS evaluation_test.cc
  LINK_LIBS brushlab_planner brushlab_test_synthetic)
brushlab_add_test(NAME planner/plan_job_test SRCS plan_job_test.cc
  LINK_LIBS brushlab_planner brushlab_test_synthetic ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
# The assessment, its record, its evaluation and the refinement on a planned
# glyph (tests/planned_glyph.h).
brushlab_add_test(NAME planner/assessment_test SRCS assessment_test.cc
  LINK_LIBS brushlab_planner brushlab_test_planned_glyph)
brushlab_add_test(NAME planner/assessment_file_test SRCS assessment_file_test.cc
  LINK_LIBS brushlab_planner brushlab_test_planned_glyph)
brushlab_add_test(NAME planner/assessment_evaluation_test SRCS assessment_evaluation_test.cc
  LINK_LIBS brushlab_planner brushlab_test_planned_glyph)
brushlab_add_test(NAME planner/plan_refinement_test SRCS plan_refinement_test.cc
  LINK_LIBS brushlab_planner brushlab_test_planned_glyph)
brushlab_add_test(NAME planner/gestures_test SRCS gestures_test.cc
  LINK_LIBS brushlab_planner brushlab_test_synthetic)
# The link's figures against the virtual robot's own clock and counts.
# The interruptions are runs of the brushlab executable, killed or cut off.
brushlab_add_test(NAME planner/link_evaluation_test SRCS link_evaluation_test.cc
  LINK_LIBS brushlab_planner brushlab_test_planned_glyph)
add_dependencies(planner_link_evaluation_test brushlab)
target_compile_definitions(planner_link_evaluation_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")
# Two calibration sessions of one sheet and one character, against the virtual
# robot's true brush and ink.
brushlab_add_test(NAME planner/offset_evaluation_test SRCS offset_evaluation_test.cc
  LINK_LIBS brushlab_planner)
