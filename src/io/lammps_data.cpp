// LAMMPS data files, atom_style sphere ("id type diameter density x y z [ix iy iz]"), so that
// LAMMPS users can bring their packings (granmix import-lammps) and so that the peer
// benchmark runs the very same states in both programs.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "granmix/lammps_data.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {
namespace {
[[noreturn]] void fail(const std::string& path, int line, const std::string& what) {
  throw std::runtime_error("LAMMPS data " + path + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what);
}
std::string strip_comment(std::string s) {
  if (auto p = s.find('#'); p != std::string::npos) s.resize(p);
  return s;
}
bool blank(const std::string& s) { return s.find_first_not_of(" \t\r") == std::string::npos; }
}  // namespace

Snapshot read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, 0, "cannot open");
  return read_lammps_data(in, path);
}

Snapshot read_lammps_data(std::istream& in, const std::string& path) {
  std::string line;
  int ln = 1;
  std::getline(in, line);  // title line
  long long natoms = -1;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool have_box[3] = {false, false, false};
  std::string section;
  struct Atom { int type; double d, rho, x, y, z; };
  std::map<long long, Atom> atoms;
  std::map<long long, Vec3> vel;
  while (std::getline(in, line)) {
    ++ln;
    const std::string s = strip_comment(line);
    if (blank(s)) continue;
    std::istringstream ss(s);
    std::string first;
    ss >> first;
    const bool header_word = std::isalpha(static_cast<unsigned char>(first[0]));
    if (header_word) {  // a section title such as "Atoms" or "Velocities"
      section = first;
      if (section != "Atoms" && section != "Velocities" && section != "Masses")
        fail(path, ln, "section '" + section + "' is not supported (atom_style sphere data expected)");
      if (section == "Atoms" && line.find('#') != std::string::npos && line.find("sphere") == std::string::npos)
        fail(path, ln, "Atoms section is not atom_style sphere");
      continue;
    }
    if (section.empty()) {
      if (s.find("atoms") != std::string::npos) {
        std::istringstream t(s);
        if (!(t >> natoms) || natoms < 0) fail(path, ln, "expected 'N atoms' with N >= 0");
      }
      for (int k = 0; k < 3; ++k) {
        const std::string tag = std::string(1, "xyz"[k]) + "lo";
        if (s.find(tag) != std::string::npos) {
          std::istringstream t(s);
          if (!(t >> lo[k] >> hi[k]) || !std::isfinite(lo[k]) || !std::isfinite(hi[k]) ||
              !(hi[k] - lo[k] > 0) || !std::isfinite(hi[k] - lo[k]))
            fail(path, ln, std::string("expected '") + "xyz"[k] + "lo " + "xyz"[k] + "hi' with finite lo < hi");
          have_box[k] = true;
        }
      }
      if (s.find("xy") != std::string::npos && s.find("xz") != std::string::npos)
        fail(path, ln, "triclinic boxes are not supported (granmix boxes are orthorhombic)");
      continue;
    }
    std::istringstream t(s);
    long long id;
    if (section == "Atoms") {
      Atom a{};
      if (!(t >> id >> a.type >> a.d >> a.rho >> a.x >> a.y >> a.z))
        fail(path, ln, "expected 'id type diameter density x y z' in Atoms");
      if (a.type < 1) fail(path, ln, "atom type must be >= 1");
      if (!(a.rho > 0) || !std::isfinite(a.rho)) fail(path, ln, "atom density must be finite and > 0");
      atoms[id] = a;
    } else if (section == "Velocities") {
      Vec3 v;
      if (!(t >> id >> v.x >> v.y >> v.z)) fail(path, ln, "expected 'id vx vy vz' in Velocities");
      vel[id] = v;
    }
  }
  for (int k = 0; k < 3; ++k)
    if (!have_box[k]) fail(path, 0, std::string("missing ") + "xyz"[k] + "lo " + "xyz"[k] + "hi line");
  if (natoms < 0) fail(path, 0, "missing 'atoms' count");
  if (static_cast<long long>(atoms.size()) != natoms)
    fail(path, 0, "header says " + std::to_string(natoms) + " atoms, Atoms section has " + std::to_string(atoms.size()));
  Snapshot s;
  s.box = Box({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  double rho = 0.0;
  for (const auto& [id, a] : atoms) {
    s.position.push_back(s.box.wrap({a.x - lo[0], a.y - lo[1], a.z - lo[2]}));
    s.radius.push_back(0.5 * a.d);
    s.species.push_back(a.type <= 1 ? 0 : 1);
    if (rho == 0.0) rho = a.rho;
    else if (a.rho != rho) fail(path, 0, "atoms have different densities (granmix uses one material)");
  }
  if (!vel.empty()) {
    for (const auto& [id, a] : atoms) {
      auto it = vel.find(id);
      if (it == vel.end()) fail(path, 0, "Velocities section has no line for atom id " + std::to_string(id));
      s.velocity.push_back(it->second);
    }
    if (vel.size() != atoms.size()) fail(path, 0, "Velocities section lists ids that are not atoms");
  }
  if (rho > 0) s.material.density = rho;
  try {
    s.validate();
  } catch (const std::exception& e) {
    fail(path, 0, e.what());
  }
  return s;
}

void write_lammps_data(const std::string& path, const Snapshot& s) {
  s.validate();
  AtomicFile file(path);  // refuses a symlink at `path`; random O_EXCL temporary
  std::ostringstream out;
  out << std::setprecision(17);
  out << "granmix snapshot (species A -> type 1, B -> type 2)\n\n" << s.size() << " atoms\n2 atom types\n\n";
  const Vec3 L = s.box.lengths();
  out << "0 " << L.x << " xlo xhi\n0 " << L.y << " ylo yhi\n0 " << L.z << " zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < s.size(); ++i)
    out << i + 1 << ' ' << s.species[i] + 1 << ' ' << 2 * s.radius[i] << ' ' << s.material.density << ' '
        << s.position[i].x << ' ' << s.position[i].y << ' ' << s.position[i].z << '\n';
  if (!s.velocity.empty()) {
    out << "\nVelocities\n\n";
    for (std::size_t i = 0; i < s.size(); ++i)
      out << i + 1 << ' ' << s.velocity[i].x << ' ' << s.velocity[i].y << ' ' << s.velocity[i].z << " 0 0 0\n";
  }
  if (!out) throw std::runtime_error("cannot write " + path + ": formatting failed");
  file.write(out.view());
  file.commit();
}

}  // namespace granmix
