# Marker detection, homography, footprint extraction, corrections.
brushlab_add_library(NAME calibration
  SRCS
    calibrate_session.cc
    corrections.cc
    extraction/footprint_refinement.cc
    extraction/polygon_coverage.cc
    footprint_extraction.cc
    sheet_homography.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} nlohmann_json::nlohmann_json Eigen3::Eigen)

brushlab_add_test(NAME calibration/calibration_test SRCS calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets brushlab_hdf5 ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/polygon_coverage_test SRCS extraction/polygon_coverage_test.cc
  LINK_LIBS brushlab_calibration ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/footprint_refinement_test SRCS extraction/footprint_refinement_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets ${OpenCV_LIBS})
add_subdirectory(review)
