# Fit-error and planner reports. Sources arrive with the report issues; it
# reads the results of the modules below it.
brushlab_add_library(NAME reports
  PUBLIC_LINK_LIBS brushlab_datasets brushlab_modeling brushlab_calibration brushlab_planner)
