// libFuzzer target: arbitrary bytes as the content of a snapshot file, through the very code
// that read_snapshot runs after reading a file (read_snapshot_image: libhdf5's core driver
// over the bytes, then every check of the reader). A std::runtime_error is the expected
// answer to a bad file; anything else (a crash, another exception, a leak, an allocation
// beyond -malloc_limit_mb, an HDF5 handle left open) is a finding.
#include <hdf5.h>

#include <cstddef>
#include <cstdlib>
#include <cstdint>
#include <stdexcept>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const granmix::Snapshot s = granmix::read_snapshot_image(data, size, "fuzz.h5");
    s.validate();  // what the reader returns must satisfy the contract
  } catch (const std::runtime_error&) {
  }
  // every file, dataset, group, attribute and type the reader opened is closed again
  if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) std::abort();
  return 0;
}
