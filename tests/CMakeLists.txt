# Shared test helpers: the gtest main (seeds randomness per test),
# temporary folders, and LinuxCNC's rs274 as an independent G-code reader.
add_library(brushlab_test_main STATIC test_main.cc test_support.cc rs274.cc)
target_link_libraries(brushlab_test_main PUBLIC GTest::gtest GTest::gmock)
# Files read and tables written through the HDF5 C API alone: the independent
# side of the tests of what brushlab's files hold.
add_library(brushlab_test_hdf5 STATIC hdf5_c_api.cc)
target_link_libraries(brushlab_test_hdf5 PUBLIC brushlab_hdf5)

# Tests that cross modules or run the CLI as a user does.
brushlab_add_test(NAME tests/cli_test SRCS cli_test.cc LINK_LIBS brushlab_datasets brushlab_hdf5)
add_dependencies(tests_cli_test brushlab)
target_compile_definitions(tests_cli_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")

# A writer that commits numbered versions of a session in a loop, for the
# kill -9 test.
add_executable(crash_writer crash_writer.cc)
target_link_libraries(crash_writer PRIVATE brushlab_datasets brushlab_virtual_robot)

# Crash safety and locking of session writes: kill -9, a second writer, a
# full disk, a read-only folder.
brushlab_add_test(NAME tests/crash_test SRCS crash_test.cc
  LINK_LIBS brushlab_datasets brushlab_virtual_robot)
add_dependencies(tests_crash_test crash_writer)
target_compile_definitions(tests_crash_test PRIVATE CRASH_WRITER_EXE="$<TARGET_FILE:crash_writer>")

# Interoperability: files written by brushlab, read back by h5py (Debian
# python3-h5py, with numpy) and by h5dump, with no brushlab code, against the
# names, types, shapes and units docs/schema.md documents. Each test writes
# its files afresh into its own folder of the build tree.
add_executable(interop_make_files interop/make_files.cc)
target_link_libraries(interop_make_files PRIVATE brushlab_datasets brushlab_virtual_robot)
foreach(reader h5py h5dump)
  add_test(NAME tests/interop.${reader}
    COMMAND ${BRUSHLAB_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/interop/check_files.py
      --reader ${reader}
      --make-files $<TARGET_FILE:interop_make_files>
      --dir ${CMAKE_CURRENT_BINARY_DIR}/interop-${reader}
      --schema ${PROJECT_SOURCE_DIR}/docs/schema.md
      --h5dump ${H5DUMP_EXECUTABLE})
  set_tests_properties(tests/interop.${reader} PROPERTIES TIMEOUT 120)
endforeach()

# A sender nobody here wrote checks the virtual controller: cncjs (npm)
# streams an exported program over the virtual robot's pseudo-terminal, and
# the sheet must come out as with brushlab's own sender.
find_program(BRUSHLAB_NODE_FOR_CNCJS node)
if(BRUSHLAB_NODE_FOR_CNCJS)
  add_test(NAME tests/interop.cncjs
    COMMAND ${BRUSHLAB_NODE_FOR_CNCJS} ${CMAKE_CURRENT_SOURCE_DIR}/interop/cncjs_stream.mjs
      --brushlab $<TARGET_FILE:brushlab>
      --dir ${CMAKE_CURRENT_BINARY_DIR}/interop-cncjs)
  set_tests_properties(tests/interop.cncjs PROPERTIES TIMEOUT 300)
else()
  message(WARNING "node not found: the cncjs check of the virtual controller is not registered")
endif()

# `brushlab acquire run` against the virtual robot over loopback: Ctrl-C
# holds, lifts and records (the run's library tests are in acquisition/).
brushlab_add_test(NAME tests/acquire_cli_test SRCS acquire_cli_test.cc
  LINK_LIBS brushlab_virtual_robot brushlab_datasets)
add_dependencies(tests_acquire_cli_test brushlab)
target_compile_definitions(tests_acquire_cli_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")

# Modelling across modules: the virtual brush's truth and session files
# with synthetic footprints (shared with bench/), the fit against the truth,
# and `brushlab fit` / `model show` / `model predict` run as a user does.
add_library(brushlab_test_synthetic STATIC synthetic_brush.cc)
target_link_libraries(brushlab_test_synthetic PUBLIC brushlab_modeling brushlab_virtual_robot
  brushlab_datasets)
# A planned glyph and small photo conditions for the planner's tests of the
# assessment and the refinement.
add_library(brushlab_test_planned_glyph STATIC planned_glyph.cc)
target_link_libraries(brushlab_test_planned_glyph PUBLIC brushlab_planner brushlab_test_synthetic)
brushlab_add_test(NAME tests/modeling_truth_test SRCS modeling_truth_test.cc
  LINK_LIBS brushlab_test_synthetic)
brushlab_add_test(NAME tests/model_cli_test SRCS model_cli_test.cc
  LINK_LIBS brushlab_test_synthetic brushlab_hdf5)
add_dependencies(tests_model_cli_test brushlab)
target_compile_definitions(tests_model_cli_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")

# The review tool: a small calibrated session (tests/calibrated_session.h)
# for its HTTP tests (and one small sheet photo, tests/small_sheet_photo.h,
# for the calibration's tests), and the browser test (Playwright driving Debian's
# chromium) against `brushlab review`.
add_library(brushlab_test_calibrated STATIC calibrated_session.cc small_sheet_photo.cc)
target_link_libraries(brushlab_test_calibrated PUBLIC brushlab_calibration brushlab_virtual_robot
  brushlab_datasets brushlab_test_main)
add_executable(make_calibrated_session make_calibrated_session.cc)
target_link_libraries(make_calibrated_session PRIVATE brushlab_test_calibrated)
find_program(BRUSHLAB_NODE node)
find_program(BRUSHLAB_CHROMIUM chromium PATHS /usr/bin)
# Registered whatever is installed: without node or chromium it reports
# itself as skipped (exit 77), so a run that did not check the page says so.
if(BRUSHLAB_NODE AND BRUSHLAB_CHROMIUM)
  add_test(NAME tests/browser.review
    COMMAND ${BRUSHLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/review.test.mjs
      --brushlab $<TARGET_FILE:brushlab>
      --make-session $<TARGET_FILE:make_calibrated_session>
      --chromium ${BRUSHLAB_CHROMIUM}
      --python ${BRUSHLAB_PYTHON3}
      --dir ${CMAKE_CURRENT_BINARY_DIR}/browser-review)
else()
  add_test(NAME tests/browser.review
    COMMAND sh -c "echo 'skipped: node or chromium not found (tools/setup installs them)'; exit 77")
endif()
set_tests_properties(tests/browser.review PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
# `brushlab plan` as a user runs it: a model fitted from the virtual brush's
# truth, 永 planned, simulated and written by the virtual robot.
brushlab_add_test(NAME tests/plan_cli_test SRCS plan_cli_test.cc
  LINK_LIBS brushlab_test_synthetic brushlab_planner)
add_dependencies(tests_plan_cli_test brushlab)
target_compile_definitions(tests_plan_cli_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")
# The fit-error report and outliers sent back to review: against the truth,
# an independent computation (h5py, numpy) and a real browser (Debian's
# chromium driven by npm playwright-core).
brushlab_add_test(NAME tests/fit_report_test SRCS fit_report_test.cc
  LINK_LIBS brushlab_test_synthetic brushlab_hdf5 nlohmann_json::nlohmann_json)
add_dependencies(tests_fit_report_test brushlab)
target_compile_definitions(tests_fit_report_test PRIVATE
  BRUSHLAB_EXE="$<TARGET_FILE:brushlab>"
  BRUSHLAB_PYTHON3="${BRUSHLAB_PYTHON3}"
  BRUSHLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CHECK_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/report/check_fit_report.py"
  BROWSER_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/report/check_fit_report_browser.mjs"
  NODE_EXE="${BRUSHLAB_NODE}"
  CHROMIUM_EXE="${BRUSHLAB_CHROMIUM}")
# The calibration report: on a calibrated session with problems put in,
# against what the session holds, an independent reading (h5py, numpy,
# html.parser) and a real browser (Debian's chromium driven by npm
# playwright-core).
brushlab_add_test(NAME tests/calibration_report_test SRCS calibration_report_test.cc
  LINK_LIBS brushlab_test_calibrated brushlab_hdf5 Eigen3::Eigen nlohmann_json::nlohmann_json)
add_dependencies(tests_calibration_report_test brushlab)
target_compile_definitions(tests_calibration_report_test PRIVATE
  BRUSHLAB_EXE="$<TARGET_FILE:brushlab>"
  BRUSHLAB_PYTHON3="${BRUSHLAB_PYTHON3}"
  BRUSHLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CHECK_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/report/check_calibration_report.py"
  BROWSER_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/report/check_calibration_report_browser.mjs"
  NODE_EXE="${BRUSHLAB_NODE}"
  CHROMIUM_EXE="${BRUSHLAB_CHROMIUM}")
# Files as users keep them (links, modes, special files, files changed
# outside brushlab, journals not folded in, work that changes nothing) and
# the messages about them, with brushlab run as a user runs it.
brushlab_add_test(NAME tests/files_test SRCS files_test.cc
  LINK_LIBS brushlab_test_calibrated brushlab_calibration brushlab_virtual_robot brushlab_datasets brushlab_hdf5)
add_dependencies(tests_files_test brushlab)
target_compile_definitions(tests_files_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")
# `brushlab demo` end to end, against the virtual robot's truth.
brushlab_add_test(NAME tests/demo_test SRCS demo_test.cc
  LINK_LIBS brushlab_calibration brushlab_modeling brushlab_virtual_robot brushlab_datasets brushlab_hdf5)
add_dependencies(tests_demo_test brushlab)
target_compile_definitions(tests_demo_test PRIVATE BRUSHLAB_EXE="$<TARGET_FILE:brushlab>")

# The virtual robot's sheet laid off and turned, measured in its photo
# through the markers' homography.
brushlab_add_test(NAME tests/sheet_placement_photo_test SRCS sheet_placement_photo_test.cc
  LINK_LIBS brushlab_virtual_robot brushlab_calibration)
