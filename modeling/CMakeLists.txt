# The polynomial footprint model: fit, evaluate, select order, robust fit.
brushlab_add_library(NAME modeling
  SRCS
    footprint_model.cc
    model_io.cc
    model_selection.cc
    model_summary.cc
    offset_order.cc
    outlier_review.cc
    prediction_io.cc
    robust_fit.cc
    session_fit.cc
    sideways_offset.cc
    synthetic.cc
    training_set.cc
  PUBLIC_LINK_LIBS brushlab_datasets Eigen3::Eigen
  PRIVATE_LINK_LIBS Ceres::ceres)

brushlab_add_test(NAME modeling/footprint_model_test SRCS footprint_model_test.cc
  LINK_LIBS brushlab_modeling)
target_compile_definitions(modeling_footprint_model_test PRIVATE
  BRUSHLAB_PYTHON3="${BRUSHLAB_PYTHON3}"
  LSTSQ_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/testdata/lstsq_fit.py")
brushlab_add_test(NAME modeling/model_io_test SRCS model_io_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/model_selection_test SRCS model_selection_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/robust_fit_test SRCS robust_fit_test.cc
  LINK_LIBS brushlab_modeling Ceres::ceres)
brushlab_add_test(NAME modeling/model_summary_test SRCS model_summary_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/prediction_io_test SRCS prediction_io_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/sideways_offset_test SRCS sideways_offset_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/offset_order_test SRCS offset_order_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/synthetic_test SRCS synthetic_test.cc
  LINK_LIBS brushlab_modeling)
brushlab_add_test(NAME modeling/session_fit_test SRCS session_fit_test.cc
  LINK_LIBS brushlab_modeling)
# Session files with known footprints (tests/synthetic_brush.h).
brushlab_add_test(NAME modeling/training_set_test SRCS training_set_test.cc
  LINK_LIBS brushlab_modeling brushlab_test_synthetic)
brushlab_add_test(NAME modeling/outlier_review_test SRCS outlier_review_test.cc
  LINK_LIBS brushlab_modeling brushlab_test_synthetic)
