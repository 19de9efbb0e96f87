#pragma once

// How a program leaves HDF5 at exit.

namespace brushlab::h5 {

// A program calls this first, before any other HDF5 call: HDF5 then leaves
// to the program what is still open at exit. A file whose close failed (a
// full disk) stays on HDF5 1.10's list, and its own cleanup at exit crashed
// closing it a second time (a segmentation fault after the one-line error).
// Every h5::File is closed by its owner, so nothing is left for it to do.
void SkipHdf5CleanupAtExit();

}  // namespace brushlab::h5
