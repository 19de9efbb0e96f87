# Marker detection, homography, footprint extraction, corrections, the review
# server. Sources arrive with the calibration issue; the target fixes the
# module's place in the dependency graph now.
brushlab_add_library(NAME calibration PUBLIC_LINK_LIBS brushlab_datasets)
