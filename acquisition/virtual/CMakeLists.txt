# The virtual robot: the brush and its footprints, the GRBL-faithful
# controller (in real or virtual time), the renderer of sheet photos and
# the synthetic ink. Nothing here runs on the lab's machine.

# The shipped brush profiles, compiled in (brush_profile.h ShippedBrushProfile).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS brushes/fresh.json brushes/worn.json)
file(READ brushes/fresh.json BRUSHLAB_FRESH_BRUSH_JSON)
file(READ brushes/worn.json BRUSHLAB_WORN_BRUSH_JSON)
configure_file(brushes/shipped_brushes.cc.in shipped_brushes.cc @ONLY)

brushlab_add_library(NAME virtual_robot
  SRCS
    brush_profile.cc
    ink_effects.cc
    photo_optics.cc
    sheet_placement.cc
    sheet_renderer.cc
    ${CMAKE_CURRENT_BINARY_DIR}/shipped_brushes.cc
    synthetic_ink.cc
    virtual_brush.cc
    virtual_controller.cc
    virtual_robot.cc
    virtual_robot_server.cc
    virtual_time_robot.cc
  PUBLIC_LINK_LIBS brushlab_acquisition brushlab_datasets brushlab_imaging
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} nlohmann_json::nlohmann_json)

brushlab_add_test(NAME acquisition/brush_profile_test SRCS brush_profile_test.cc
  LINK_LIBS brushlab_virtual_robot)
brushlab_add_test(NAME acquisition/virtual_brush_test SRCS virtual_brush_test.cc
  LINK_LIBS brushlab_virtual_robot Eigen3::Eigen)
brushlab_add_test(NAME acquisition/sheet_renderer_test SRCS sheet_renderer_test.cc
  LINK_LIBS brushlab_virtual_robot ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
brushlab_add_test(NAME acquisition/photo_optics_test SRCS photo_optics_test.cc
  LINK_LIBS brushlab_virtual_robot ${OpenCV_LIBS})
brushlab_add_test(NAME acquisition/ink_effects_test SRCS ink_effects_test.cc
  LINK_LIBS brushlab_virtual_robot ${OpenCV_LIBS})
brushlab_add_test(NAME acquisition/sheet_placement_test SRCS sheet_placement_test.cc
  LINK_LIBS brushlab_virtual_robot)
brushlab_add_test(NAME acquisition/synthetic_ink_test SRCS synthetic_ink_test.cc
  LINK_LIBS brushlab_virtual_robot)
brushlab_add_test(NAME acquisition/virtual_robot_test SRCS virtual_robot_test.cc
  LINK_LIBS brushlab_virtual_robot)
brushlab_add_test(NAME acquisition/virtual_controller_test SRCS virtual_controller_test.cc
  LINK_LIBS brushlab_virtual_robot)
brushlab_add_test(NAME acquisition/virtual_time_robot_test SRCS virtual_time_robot_test.cc
  LINK_LIBS brushlab_virtual_robot)
brushlab_add_test(NAME acquisition/virtual_robot_server_test SRCS virtual_robot_server_test.cc
  LINK_LIBS brushlab_virtual_robot)
