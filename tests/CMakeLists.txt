# Shared test helpers: the gtest main (seeds randomness per test) and
# temporary folders.
add_library(brushlab_test_main STATIC test_main.cc test_support.cc)
target_link_libraries(brushlab_test_main PUBLIC GTest::gtest GTest::gmock)

# Tests that cross modules or run the CLI as a user does.
brushlab_add_test(NAME tests/cli_test SRCS cli_test.cc LINK_LIBS brushlab_datasets brushlab_hdf5)
add_dependencies(tests_cli_test brushlab crash_writer)
target_compile_definitions(tests_cli_test PRIVATE
  BRUSHLAB_EXE="$<TARGET_FILE:brushlab>" CRASH_WRITER_EXE="$<TARGET_FILE:crash_writer>")

# A writer that commits numbered versions of a session in a loop, for the
# kill -9 test.
add_executable(crash_writer crash_writer.cc)
target_link_libraries(crash_writer PRIVATE brushlab_datasets brushlab_acquisition)
