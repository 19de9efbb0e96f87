# Character input, medial axes, trajectory search, kinematics, simulation.
# Sources arrive with the planner issue.
brushlab_add_library(NAME planner PUBLIC_LINK_LIBS brushlab_modeling)
