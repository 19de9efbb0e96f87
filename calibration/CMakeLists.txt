# Marker detection, homography, footprint extraction, corrections.
brushlab_add_library(NAME calibration
  SRCS
    calibrate_session.cc
    corrections.cc
    footprint_crop.cc
    footprint_extraction.cc
    sheet_homography.cc
    stored_calibration.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} nlohmann_json::nlohmann_json)

brushlab_add_test(NAME calibration/calibration_test SRCS calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets brushlab_hdf5 ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/footprint_crop_test SRCS footprint_crop_test.cc
  LINK_LIBS brushlab_calibration brushlab_datasets ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/stored_calibration_test SRCS stored_calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_datasets brushlab_hdf5)
add_subdirectory(review)
