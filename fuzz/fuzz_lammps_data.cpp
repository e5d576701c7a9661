// libFuzzer target: arbitrary bytes as a LAMMPS data file, through read_lammps_data (the
// stream form that the file form calls). std::runtime_error is the expected answer to bad
// input; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "granmix/lammps_data.hpp"
#include "granmix/snapshot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const granmix::Snapshot s = granmix::read_lammps_data(in, "fuzz.data");
    s.validate();
  } catch (const std::runtime_error&) {
  }
  return 0;
}
