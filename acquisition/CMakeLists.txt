# The acquisition on the lab's machine: the grid plan, the kinematics, the
# G-code program and its motion time, the GRBL link and the durable run.
# Builds without OpenCV; the virtual robot is in virtual/.
brushlab_add_library(NAME acquisition
  SRCS
    acquisition_run.cc
    commit_cost.cc
    grbl.cc
    grid_plan.cc
    kinematics.cc
    motion.cc
    motion_time.cc
  PUBLIC_LINK_LIBS brushlab_datasets)

brushlab_add_test(NAME acquisition/commit_cost_test SRCS commit_cost_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/grid_plan_test SRCS grid_plan_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/kinematics_test SRCS kinematics_test.cc
  LINK_LIBS brushlab_acquisition)
# Exports the default grid's program and runs LinuxCNC's rs274 (Debian
# linuxcnc-uspace) on it; fails if rs274 is missing.
brushlab_add_test(NAME acquisition/motion_test SRCS motion_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/grbl_test SRCS grbl_test.cc
  LINK_LIBS brushlab_acquisition)
brushlab_add_test(NAME acquisition/motion_time_test SRCS motion_time_test.cc
  LINK_LIBS brushlab_acquisition)

add_subdirectory(virtual)

# Runs against the virtual robot over loopback (tests/served_robot.h).
brushlab_add_test(NAME acquisition/acquisition_run_test SRCS acquisition_run_test.cc
  LINK_LIBS brushlab_acquisition brushlab_virtual_robot brushlab_datasets)
