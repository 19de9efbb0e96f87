brushlab_add_library(NAME datasets
  SRCS
    brushlab_file.cc
    calibration_records.cc
    correction_log.cc
    deflated_chunks.cc
    file_kind.cc
    file_transaction.cc
    footprint.cc
    marker_dictionary.cc
    h5.cc
    huge_pages.cc
    model_file.cc
    plan_records.cc
    provenance.cc
    review_requests.cc
    schema.cc
    session.cc
    session_journal.cc
    statistics.cc
    summary.cc
  PRIVATE_LINK_LIBS brushlab_hdf5 OpenSSL::Crypto PkgConfig::UUID PkgConfig::LIBDEFLATE)

brushlab_add_test(NAME datasets/h5_test SRCS h5_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/deflated_chunks_test SRCS deflated_chunks_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/session_test SRCS session_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/session_journal_test SRCS session_journal_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/schema_test SRCS schema_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/file_transaction_test SRCS file_transaction_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/footprint_test SRCS footprint_test.cc
  LINK_LIBS brushlab_datasets)
brushlab_add_test(NAME datasets/statistics_test SRCS statistics_test.cc
  LINK_LIBS brushlab_datasets)
brushlab_add_test(NAME datasets/record_table_test SRCS record_table_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/provenance_test SRCS provenance_test.cc
  LINK_LIBS brushlab_datasets)
brushlab_add_test(NAME datasets/file_kind_test SRCS file_kind_test.cc
  LINK_LIBS brushlab_datasets)
# Against OpenCV's own aruco dictionaries (the library itself does not link
# OpenCV).
brushlab_add_test(NAME datasets/marker_dictionary_test SRCS marker_dictionary_test.cc
  LINK_LIBS brushlab_datasets ${OpenCV_LIBS})
brushlab_add_test(NAME datasets/brushlab_file_test SRCS brushlab_file_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
brushlab_add_test(NAME datasets/review_requests_test SRCS review_requests_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5 brushlab_test_hdf5)
brushlab_add_test(NAME datasets/model_file_test SRCS model_file_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5 brushlab_test_hdf5)
brushlab_add_test(NAME datasets/summary_test SRCS summary_test.cc
  LINK_LIBS brushlab_datasets brushlab_hdf5)
# The record types' columns against what the HDF5 C API reads and writes
# (tests/hdf5_c_api.h).
brushlab_add_test(NAME datasets/correction_log_test SRCS correction_log_test.cc
  LINK_LIBS brushlab_datasets brushlab_test_hdf5)
brushlab_add_test(NAME datasets/calibration_records_test SRCS calibration_records_test.cc
  LINK_LIBS brushlab_datasets brushlab_test_hdf5)
brushlab_add_test(NAME datasets/plan_records_test SRCS plan_records_test.cc
  LINK_LIBS brushlab_datasets brushlab_test_hdf5)
# Against the kernel's record of the advice (/proc/self/smaps).
brushlab_add_test(NAME datasets/huge_pages_test SRCS huge_pages_test.cc
  LINK_LIBS brushlab_datasets)
