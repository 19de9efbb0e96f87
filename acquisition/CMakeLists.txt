# The shipped brush profiles, compiled in (brush_profile.h ShippedBrushProfile).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS brushes/fresh.json brushes/worn.json)
file(READ brushes/fresh.json BRUSHLAB_FRESH_BRUSH_JSON)
file(READ brushes/worn.json BRUSHLAB_WORN_BRUSH_JSON)
configure_file(brushes/shipped_brushes.cc.in shipped_brushes.cc @ONLY)

brushlab_add_library(NAME acquisition
  SRCS
    acquisition_run.cc
    brush_profile.cc
    grbl.cc
    grid_plan.cc
    ink_effects.cc
    kinematics.cc
    motion.cc
    motion_time.cc
    photo_optics.cc
    sheet_placement.cc
    sheet_renderer.cc
    ${CMAKE_CURRENT_BINARY_DIR}/shipped_brushes.cc
    synthetic_ink.cc
    virtual_brush.cc
    virtual_controller.cc
    virtual_robot.cc
    virtual_time_robot.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} nlohmann_json::nlohmann_json)

brushlab_add_test(NAME acquisition/grid_plan_test SRCS grid_plan_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/kinematics_test SRCS kinematics_test.cc
  LINK_LIBS brushlab_acquisition)
# Exports the default grid's program and runs LinuxCNC's rs274 (Debian
# linuxcnc-uspace) on it; fails if rs274 is missing.
brushlab_add_test(NAME acquisition/motion_test SRCS motion_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/brush_profile_test SRCS brush_profile_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/virtual_brush_test SRCS virtual_brush_test.cc
  LINK_LIBS brushlab_acquisition Eigen3::Eigen)
brushlab_add_test(NAME acquisition/sheet_renderer_test SRCS sheet_renderer_test.cc
  LINK_LIBS brushlab_acquisition ${OpenCV_LIBS})
brushlab_add_test(NAME acquisition/photo_optics_test SRCS photo_optics_test.cc
  LINK_LIBS brushlab_acquisition ${OpenCV_LIBS})
brushlab_add_test(NAME acquisition/ink_effects_test SRCS ink_effects_test.cc
  LINK_LIBS brushlab_acquisition ${OpenCV_LIBS})
brushlab_add_test(NAME acquisition/grbl_test SRCS grbl_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/motion_time_test SRCS motion_time_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/sheet_placement_test SRCS sheet_placement_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/virtual_robot_truth_test SRCS virtual_robot_truth_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/virtual_controller_test SRCS virtual_controller_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/virtual_time_robot_test SRCS virtual_time_robot_test.cc
  LINK_LIBS brushlab_acquisition)
