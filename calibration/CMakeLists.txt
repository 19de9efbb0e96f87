# Marker detection, homography, footprint extraction, corrections.
brushlab_add_library(NAME calibration
  SRCS
    calibrate_session.cc
    camera_model.cc
    charuco_calibration.cc
    corrections.cc
    footprint_extraction.cc
    lens_resampling.cc
    marker_edges.cc
    marker_lens_fit.cc
    sheet_homography.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} Ceres::ceres nlohmann_json::nlohmann_json)

brushlab_add_test(NAME calibration/calibration_test SRCS calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets brushlab_hdf5 ${OpenCV_LIBS})
add_subdirectory(review)
brushlab_add_test(NAME calibration/marker_lens_fit_test SRCS marker_lens_fit_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets)
brushlab_add_test(NAME calibration/lens_calibration_test SRCS lens_calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets brushlab_hdf5 ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/charuco_calibration_test SRCS charuco_calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets ${OpenCV_LIBS})
