# Pages a person reads: the fit-error report of a footprint model, the
# calibration report of a session and the page about a plan (self-contained
# HTML with inline SVG figures, summary files, a PDF through Chromium), on
# one HTML/SVG toolkit.
brushlab_add_library(NAME reports
  SRCS
    calibration_report.cc
    fit_report.cc
    html_page.cc
    plan_report.cc
    svg_plot.cc
  PUBLIC_LINK_LIBS brushlab_datasets brushlab_modeling brushlab_calibration brushlab_planner
  PRIVATE_LINK_LIBS nlohmann_json::nlohmann_json)

brushlab_add_test(NAME reports/svg_plot_test SRCS svg_plot_test.cc LINK_LIBS brushlab_reports)
brushlab_add_test(NAME reports/html_page_test SRCS html_page_test.cc LINK_LIBS brushlab_reports)
# Unit tests on hand-made inputs; `brushlab report ...` run end to end is
# tested in tests/.
brushlab_add_test(NAME reports/fit_report_test SRCS fit_report_test.cc
  LINK_LIBS brushlab_reports brushlab_datasets nlohmann_json::nlohmann_json)
brushlab_add_test(NAME reports/calibration_report_test SRCS calibration_report_test.cc
  LINK_LIBS brushlab_reports brushlab_test_calibrated brushlab_datasets nlohmann_json::nlohmann_json)
brushlab_add_test(NAME reports/plan_report_test SRCS plan_report_test.cc
  LINK_LIBS brushlab_reports brushlab_test_synthetic ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
