# Photo encoding and decoding in one place (libjpeg-turbo, libpng, libtiff
# behind an OpenCV-free header).
brushlab_add_library(NAME imaging
  SRCS photo_io.cc
  PUBLIC_LINK_LIBS brushlab_datasets
  PRIVATE_LINK_LIBS ${OpenCV_LIBS} JPEG::JPEG PNG::PNG TIFF::TIFF)

brushlab_add_test(NAME imaging/photo_io_test SRCS photo_io_test.cc
  LINK_LIBS brushlab_imaging ${OpenCV_LIBS} ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
