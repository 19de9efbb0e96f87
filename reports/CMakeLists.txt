# Pages a person reads: the fit-error report of a footprint model (HTML with
# inline SVG figures, summary.json, residuals.csv, a PDF through Chromium).
brushlab_add_library(NAME reports
  SRCS
    fit_report.cc
    svg_plot.cc
  PUBLIC_LINK_LIBS brushlab_datasets brushlab_modeling brushlab_calibration brushlab_planner
  PRIVATE_LINK_LIBS nlohmann_json::nlohmann_json)

brushlab_add_test(NAME reports/svg_plot_test SRCS svg_plot_test.cc LINK_LIBS brushlab_reports)
