// LAMMPS data files, atom_style sphere ("id type diameter density x y z [ix iy iz]"), so that
// LAMMPS users can bring their packings (granmix import-lammps), so that the peer benchmark
// runs the very same states in both programs, and so that the states of a `granmix
// lammps-deck` run come back with the material they were made with (the title line's record).
#include <charconv>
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

/// The Material fields a record may hold, by configuration key.
struct Field {
  const char* key;
  double Material::*member;
};
constexpr Field kFields[] = {{"stiffness", &Material::stiffness},
                             {"viscosity", &Material::viscosity},
                             {"hertz_stiffness", &Material::hertz_stiffness},
                             {"hertz_restitution", &Material::hertz_restitution},
                             {"hertz_max_overlap", &Material::hertz_max_overlap},
                             {"background_viscosity", &Material::background_viscosity}};
const Field* field(const std::string& key) {
  for (const auto& f : kFields)
    if (key == f.key) return &f;
  return nullptr;
}
std::string shortest(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}
}  // namespace

std::vector<std::string> material_parameters(const std::string& law) {
  if (law == "linear") return {"stiffness", "viscosity", "background_viscosity"};
  if (law == "hertz") return {"hertz_stiffness", "hertz_restitution", "hertz_max_overlap", "background_viscosity"};
  throw std::invalid_argument("material: law '" + law + "' is not a registered contact law (linear, hertz)");
}

std::string material_record_text(const Material& m) {
  std::string out = std::string(kMaterialMarker) + " law=" + m.law;
  for (const auto& key : material_parameters(m.law)) out += " " + key + "=" + shortest(m.*(field(key)->member));
  return out;
}

MaterialRecord parse_material_record(const std::string& title, const std::string& origin) {
  MaterialRecord r;
  const auto at = title.find(kMaterialMarker);
  if (at == std::string::npos) return r;
  std::istringstream words(title.substr(at + std::string(kMaterialMarker).size()));
  std::string w;
  auto bad = [&](const std::string& what) {
    throw std::invalid_argument(origin + ": material record in the title line: " + what);
  };
  while (words >> w) {
    const auto eq = w.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == w.size()) bad("'" + w + "' is not key=value");
    const std::string key = w.substr(0, eq), value = w.substr(eq + 1);
    if (key == "law") {
      r.law = value;
      continue;
    }
    if (!field(key)) bad("unknown key '" + key + "' (known: law, stiffness, viscosity, background_viscosity, hertz_*)");
    double x = 0;
    const auto res = std::from_chars(value.data(), value.data() + value.size(), x);
    if (res.ec != std::errc() || res.ptr != value.data() + value.size() || !std::isfinite(x))
      bad(key + " = '" + value + "' is not a finite number");
    r.values[key] = x;
  }
  return r;
}

Material resolve_material(const MaterialRecord& given, const MaterialRecord& recorded, double density,
                          const std::string& origin) {
  Material m;
  m.density = density;
  const std::optional<std::string> law = given.law ? given.law : recorded.law;
  if (!law)
    throw std::invalid_argument(origin + ": the contact law is neither recorded in the data file's title (\"" +
                                std::string(kMaterialMarker) + " law=...\") nor given (--law linear|hertz)");
  m.law = *law;
  std::string missing;
  for (const auto& key : material_parameters(m.law)) {
    auto g = given.values.find(key);
    auto r = recorded.values.find(key);
    if (g != given.values.end()) m.*(field(key)->member) = g->second;
    else if (r != recorded.values.end()) m.*(field(key)->member) = r->second;
    else {
      std::string opt = key;
      for (auto& c : opt)
        if (c == '_') c = '-';
      missing += (missing.empty() ? "" : ", ") + key + " (--" + opt + ")";
    }
  }
  if (!missing.empty())
    throw std::invalid_argument(origin + ": the " + m.law + " law needs " + missing +
                                ": neither recorded in the data file's title nor given as an option");
  try {
    m.validate();
  } catch (const std::exception& e) {
    throw std::invalid_argument(origin + ": " + e.what());
  }
  return m;
}

Snapshot read_lammps_data(const std::string& path) { return read_lammps_data_file(path).snapshot; }

Snapshot read_lammps_data(std::istream& in, const std::string& path) { return read_lammps_data_file(in, path).snapshot; }

LammpsData read_lammps_data_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, 0, "cannot open");
  return read_lammps_data_file(in, path);
}

LammpsData read_lammps_data_file(std::istream& in, const std::string& path) {
  std::string line;
  int ln = 1;
  std::getline(in, line);  // title line
  LammpsData data;
  try {
    data.recorded = parse_material_record(line, "LAMMPS data " + path + ":1");
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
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
  // what the title records over the paper's values (read_lammps_data's contract)
  if (data.recorded.law) s.material.law = *data.recorded.law;
  for (const auto& [key, v] : data.recorded.values) s.material.*(field(key)->member) = v;
  try {
    s.validate();
  } catch (const std::exception& e) {
    fail(path, 0, e.what());
  }
  data.snapshot = std::move(s);
  return data;
}

void write_lammps_data(const std::string& path, const Snapshot& s) {
  s.validate();
  AtomicFile file(path);  // refuses a symlink at `path`; random O_EXCL temporary
  std::ostringstream out;
  out << std::setprecision(17);
  out << "granmix snapshot (species A -> type 1, B -> type 2); " << material_record_text(s.material) << "\n\n"
      << s.size() << " atoms\n2 atom types\n\n";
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
