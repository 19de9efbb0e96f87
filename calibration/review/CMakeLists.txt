# The review tool's server (brushlab review): the session state behind the
# page and the HTTP server; the page itself is the plain files in web/.
brushlab_add_library(NAME review
  SRCS
    review_server.cc
    review_session.cc
  PUBLIC_LINK_LIBS brushlab_calibration brushlab_datasets
  PRIVATE_LINK_LIBS brushlab_modeling PkgConfig::HTTPLIB ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
# Where a build run from the source tree finds the page (FindReviewWebRoot).
target_compile_definitions(brushlab_review PRIVATE
  BRUSHLAB_REVIEW_SOURCE_WEB="${CMAKE_CURRENT_SOURCE_DIR}/web")

brushlab_add_test(NAME calibration/review_server_test SRCS review_server_test.cc
  LINK_LIBS brushlab_review brushlab_test_calibrated brushlab_calibration brushlab_modeling brushlab_hdf5
    PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
brushlab_add_test(NAME calibration/review_session_test SRCS review_session_test.cc
  LINK_LIBS brushlab_review brushlab_test_calibrated brushlab_calibration brushlab_test_hdf5 ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS}
    nlohmann_json::nlohmann_json)
