# Photo encoding and decoding in one place (OpenCV's imdecode and imencode
# behind an OpenCV-free header).
brushlab_add_library(NAME imaging
  SRCS photo_io.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS})

brushlab_add_test(NAME imaging/photo_io_test SRCS photo_io_test.cc
  LINK_LIBS brushlab_imaging ${OpenCV_LIBS})
