brushlab_add_library(NAME acquisition
  SRCS
    grid_plan.cc
    kinematics.cc
  PUBLIC_LINK_LIBS brushlab_datasets)

brushlab_add_test(NAME acquisition/grid_plan_test SRCS grid_plan_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/kinematics_test SRCS kinematics_test.cc
  LINK_LIBS brushlab_acquisition)
