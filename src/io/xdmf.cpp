// XDMF 3 light-data file next to an HDF5 snapshot (include/granmix/xdmf.hpp).
#include "granmix/xdmf.hpp"

#include "granmix/atomic_file.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "xdmf_grids.hpp"

namespace granmix {

std::string xdmf_path_for(const std::string& h5_path) {
  std::filesystem::path p(h5_path);
  p.replace_extension(".xdmf");
  return p.string();
}

std::string xdmf_box_path_for(const std::string& h5_path) {
  std::filesystem::path p(h5_path);
  p.replace_extension();
  return p.string() + "_box.xdmf";
}

std::string xdmf_text(const std::string& h5_file, const Snapshot& s) {
  const Vec3 L = s.box.lengths();
  std::ostringstream o;
  o << xml::header() << "    <Information Name=\"format\" Value=\"granmix-snapshot 2\"/>\n"
    << "    <Information Name=\"box_lengths\" Value=\"" << exact_text(L.x) << " " << exact_text(L.y) << " "
    << exact_text(L.z) << "\"/>\n"
    << "    <Information Name=\"stage\" Value=\"" << xml::escape(s.stage) << "\"/>\n";
  xml::particle_grid(o, "    ", "particles", xml::escape(h5_file), s.size(), s.time, 0, 1, !s.velocity.empty());
  o << xml::footer();
  return o.str();
}

std::string xdmf_box_text(const Snapshot& s) {
  std::ostringstream o;
  o << xml::header();
  xml::box_grid(o, "    ", "box", s.box.lengths(), s.time);
  o << xml::footer();
  return o.str();
}

void write_xdmf(const std::string& h5_path, const Snapshot& s) {
  s.validate();
  const std::string h5_name = std::filesystem::path(h5_path).filename().string();
  const std::string particles = xdmf_path_for(h5_path);
  write_file_atomically(particles, xdmf_text(h5_name, s));
  try {
    write_file_atomically(xdmf_box_path_for(h5_path), xdmf_box_text(s));
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(particles, ec);  // both files or neither
    throw;
  }
}

}  // namespace granmix
