# Marker detection, homography, footprint extraction, corrections.
brushlab_add_library(NAME calibration
  SRCS
    across_origin.cc
    calibrate_session.cc
    camera_model.cc
    charuco_calibration.cc
    corrections.cc
    extraction/back_rays.cc
    extraction/checks.cc
    extraction/common.cc
    extraction/dark_region.cc
    extraction/edge_models.cc
    extraction/extraction_options.cc
    extraction/finish.cc
    extraction/flags.cc
    extraction/footprint_refinement.cc
    extraction/levels.cc
    extraction/outline.cc
    extraction/patch.cc
    extraction/polygon_coverage.cc
    extraction/reference_line.cc
    extraction/split_tip_fit.cc
    extraction/stroke_body.cc
    extraction/tip.cc
    extraction/tip_fit.cc
    extraction/tip_ink.cc
    extraction/tip_prongs.cc
    footprint_crop.cc
    footprint_extraction.cc
    lens_resampling.cc
    registration_storage.cc
    marker_edges.cc
    marker_lens_fit.cc
    sheet_homography.cc
    sheet_registration.cc
    stored_calibration.cc
    truth_comparison.cc
  PUBLIC_LINK_LIBS brushlab_datasets brushlab_imaging
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} Ceres::ceres nlohmann_json::nlohmann_json Eigen3::Eigen)

# The extraction measured on the virtual robot's photos: links the renderer,
# which the calibration library itself does not.
brushlab_add_library(NAME calibration_benchmark
  SRCS
    benchmark_families.cc
    benchmark_overlay.cc
    extraction_benchmark.cc
  PUBLIC_LINK_LIBS brushlab_calibration brushlab_virtual_robot brushlab_modeling
  PRIVATE_LINK_LIBS ${OpenCV_LIBS})

brushlab_add_test(NAME calibration/truth_comparison_test SRCS truth_comparison_test.cc
  LINK_LIBS brushlab_calibration)
brushlab_add_test(NAME calibration/extraction_benchmark_test SRCS extraction_benchmark_test.cc
  LINK_LIBS brushlab_calibration_benchmark)
brushlab_add_test(NAME calibration/benchmark_families_test SRCS benchmark_families_test.cc
  LINK_LIBS brushlab_calibration_benchmark)
# The extraction's stages, each on small drawn patches.
add_library(brushlab_extraction_testing STATIC extraction/synthetic_patch.cc)
target_link_libraries(brushlab_extraction_testing PUBLIC brushlab_calibration ${OpenCV_LIBS})
foreach(stage common synthetic_patch edge_models extraction_options flags patch stroke_body reference_line
              levels dark_region back_rays outline finish tip tip_fit tip_fit_solver split_tip_fit tip_ink tip_prongs checks)
  brushlab_add_test(NAME calibration/extraction_${stage}_test SRCS extraction/${stage}_test.cc
    LINK_LIBS brushlab_extraction_testing brushlab_calibration brushlab_datasets ${OpenCV_LIBS})
endforeach()
target_link_libraries(calibration_extraction_tip_fit_solver_test PRIVATE Eigen3::Eigen)

# Against the renderer's truth, on one small photo (tests/small_sheet_photo.h).
brushlab_add_test(NAME calibration/sheet_homography_test SRCS sheet_homography_test.cc
  LINK_LIBS brushlab_test_calibrated brushlab_calibration)
brushlab_add_test(NAME calibration/footprint_extraction_test SRCS footprint_extraction_test.cc
  LINK_LIBS brushlab_test_calibrated brushlab_calibration_benchmark brushlab_calibration)
brushlab_add_test(NAME calibration/calibrate_session_test SRCS calibrate_session_test.cc
  LINK_LIBS brushlab_test_calibrated brushlab_calibration brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME calibration/camera_model_test SRCS camera_model_test.cc
  LINK_LIBS brushlab_calibration ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/lens_resampling_test SRCS lens_resampling_test.cc
  LINK_LIBS brushlab_calibration ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/marker_edges_test SRCS marker_edges_test.cc
  LINK_LIBS brushlab_calibration ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/registration_storage_test SRCS registration_storage_test.cc
  LINK_LIBS brushlab_calibration brushlab_datasets brushlab_test_hdf5)
brushlab_add_test(NAME calibration/benchmark_overlay_test SRCS benchmark_overlay_test.cc
  LINK_LIBS brushlab_test_calibrated brushlab_calibration_benchmark ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
brushlab_add_test(NAME calibration/corrections_test SRCS corrections_test.cc
  LINK_LIBS brushlab_calibration brushlab_datasets)
brushlab_add_test(NAME calibration/sheet_registration_test SRCS sheet_registration_test.cc
  LINK_LIBS brushlab_calibration brushlab_virtual_robot brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME calibration/polygon_coverage_test SRCS extraction/polygon_coverage_test.cc
  LINK_LIBS brushlab_calibration ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/footprint_refinement_test SRCS extraction/footprint_refinement_test.cc
  LINK_LIBS brushlab_calibration brushlab_virtual_robot brushlab_datasets ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/footprint_crop_test SRCS footprint_crop_test.cc
  LINK_LIBS brushlab_calibration brushlab_datasets ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
brushlab_add_test(NAME calibration/stored_calibration_test SRCS stored_calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_datasets brushlab_hdf5 brushlab_test_hdf5)
add_subdirectory(review)
brushlab_add_test(NAME calibration/marker_lens_fit_test SRCS marker_lens_fit_test.cc
  LINK_LIBS brushlab_calibration brushlab_virtual_robot brushlab_datasets)
brushlab_add_test(NAME calibration/lens_calibration_test SRCS lens_calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_virtual_robot brushlab_datasets brushlab_hdf5 ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/charuco_calibration_test SRCS charuco_calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_virtual_robot brushlab_datasets ${OpenCV_LIBS})
brushlab_add_test(NAME calibration/across_origin_test SRCS across_origin_test.cc
  LINK_LIBS brushlab_calibration)
