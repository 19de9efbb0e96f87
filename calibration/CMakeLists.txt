# Marker detection, homography, footprint extraction, corrections.
brushlab_add_library(NAME calibration
  SRCS
    calibrate_session.cc
    corrections.cc
    extraction/back_rays.cc
    extraction/checks.cc
    extraction/common.cc
    extraction/dark_region.cc
    extraction/edge_models.cc
    extraction/extraction_options.cc
    extraction/flags.cc
    extraction/levels.cc
    extraction/outline.cc
    extraction/patch.cc
    extraction/reference_line.cc
    extraction/stroke_body.cc
    extraction/tip.cc
    footprint_extraction.cc
    sheet_homography.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} nlohmann_json::nlohmann_json)

# The extraction's stages, each on small drawn patches.
add_library(brushlab_extraction_testing STATIC extraction/synthetic_patch.cc)
target_link_libraries(brushlab_extraction_testing PUBLIC brushlab_calibration ${OpenCV_LIBS})
foreach(stage edge_models extraction_options flags patch stroke_body reference_line levels dark_region
              back_rays outline tip checks)
  brushlab_add_test(NAME calibration/extraction_${stage}_test SRCS extraction/${stage}_test.cc
    LINK_LIBS brushlab_extraction_testing brushlab_calibration brushlab_datasets ${OpenCV_LIBS})
endforeach()

brushlab_add_test(NAME calibration/calibration_test SRCS calibration_test.cc
  LINK_LIBS brushlab_calibration brushlab_acquisition brushlab_datasets brushlab_hdf5 ${OpenCV_LIBS})
add_subdirectory(review)
