# Every external dependency is found here, with the version Debian bookworm
# ships (tools/debian-packages.txt installs them).

# FindHDF5 needs the C language enabled (project(... C CXX)).
find_package(HDF5 1.10 REQUIRED COMPONENTS C HL)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenSSL 3 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(GTest 1.12 REQUIRED)
find_package(benchmark 1.7 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco ximgproc freetype)
# The program links OpenCV without imgcodecs and ximgproc: imgcodecs brings
# GDAL, Poppler and ~140 more shared libraries, loaded at every start (0.2 s
# of CPU and 40 MB, more than calibrating a photo's markers). Photos are
# decoded by libjpeg-turbo, libpng and libtiff (imaging/photo_io.h); tests
# that compare with OpenCV's codecs or thinning link the reference libraries.
set(BRUSHLAB_OPENCV_REFERENCE_LIBS opencv_imgcodecs opencv_ximgproc)
list(REMOVE_ITEM OpenCV_LIBS ${BRUSHLAB_OPENCV_REFERENCE_LIBS})
find_package(JPEG REQUIRED)
find_package(PNG 1.6 REQUIRED)
find_package(TIFF 4 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
# Robust fitting of the footprint model (modeling/robust_fit.cc).
find_package(Ceres 2.1 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(UUID REQUIRED IMPORTED_TARGET uuid)
# Deflating and inflating the chunks of images on every core (datasets/deflated_chunks.h).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate>=1.14)
# The interoperability tests read files with Debian's python3-h5py: prefer
# the system interpreter, which is the one that has it.
find_program(BRUSHLAB_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT BRUSHLAB_PYTHON3)
  find_program(BRUSHLAB_PYTHON3 python3 REQUIRED)
endif()
find_program(H5DUMP_EXECUTABLE h5dump REQUIRED)
# Browser tests and PDF reports: Debian's chromium, driven by Node.js with
# npm playwright-core (package-lock.json).
find_program(BRUSHLAB_CHROMIUM NAMES chromium chromium-browser)
find_program(BRUSHLAB_NODE node)

add_library(brushlab_hdf5 INTERFACE)
target_include_directories(brushlab_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(brushlab_hdf5 INTERFACE ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES})
target_compile_definitions(brushlab_hdf5 INTERFACE ${HDF5_DEFINITIONS})
# The local web server of `brushlab review` (calibration/review/): Debian
# ships cpp-httplib with a pkg-config file and no CMake package.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
