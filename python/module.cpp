// granmix._granmix: the Python extension behind the package granmix (docs/python.md). It calls
// the library functions the CLI commands call (apps/cmd_*.cpp) and hands back numpy arrays and
// dicts; the package (python/granmix/__init__.py) adds the tables (pandas when present) and
// the TOML-path-or-text rule. Library exceptions become Python exceptions with the library's
// message (std::invalid_argument / std::domain_error: ValueError, others: RuntimeError).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "degenerate.hpp"  // apps/: the check the mechanics commands make
#include "granmix/analysis.hpp"
#include "granmix/config.hpp"
#include "granmix/detector.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/material.hpp"
#include "granmix/mixture.hpp"
#include "granmix/run.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/theory.hpp"
#include "granmix/version.hpp"
#ifdef GRANMIX_HAVE_PORES
#include "granmix/pores.hpp"
#endif
#ifdef GRANMIX_HAVE_SUNDIALS
#include "granmix/fire.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/linear_response.hpp"
#endif

namespace py = pybind11;
using namespace granmix;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// ------------------------------------------------------------------ JSON -> Python
/// JSON as Python objects; null (a non-finite number in granmix's JSON) becomes NaN.
py::object to_py(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::float_(NAN);
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& x : j) l.append(to_py(x));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_py(v);
      return d;
    }
    default: return py::none();
  }
}

// ------------------------------------------------------------------ arrays
py::array_t<double> vec3_array(const std::vector<Vec3>& v) {
  py::array_t<double> a({py::ssize_t(v.size()), py::ssize_t(3)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) m(py::ssize_t(i), k) = v[i][k];
  return a;
}
template <class T>
py::array_t<T> array_of(const std::vector<T>& v) {
  py::array_t<T> a(py::ssize_t(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}
/// An (N, 3) array as Vec3s; `what` names the field in the error.
std::vector<Vec3> vec3_list(py::handle h, const char* what) {
  const Array a = Array::ensure(h);
  if (!a) throw std::invalid_argument(std::string(what) + ": not an array of numbers");
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw std::invalid_argument(std::string(what) + ": must have shape (N, 3)");
  std::vector<Vec3> v(std::size_t(a.shape(0)));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[std::size_t(i)] = {r(i, 0), r(i, 1), r(i, 2)};
  return v;
}
template <class T>
std::vector<T> list_of(py::handle h, const char* what) {
  const auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a) throw std::invalid_argument(std::string(what) + ": not an array of numbers");
  if (a.ndim() > 1) throw std::invalid_argument(std::string(what) + ": must be one-dimensional");
  return std::vector<T>(a.data(), a.data() + a.size());
}
std::vector<double> doubles(const Array& a) { return std::vector<double>(a.data(), a.data() + a.size()); }

// ------------------------------------------------------------------ material and snapshot
#define GRANMIX_MATERIAL_FIELDS(X)                                                              \
  X(density) X(stiffness) X(viscosity) X(hertz_stiffness) X(hertz_restitution) X(hertz_max_overlap) \
  X(background_viscosity) X(friction) X(tangential_stiffness) X(tangential_viscosity)

py::dict material_dict(const Material& m) {
  py::dict d;
  d["law"] = m.law;
#define X(f) d[#f] = m.f;
  GRANMIX_MATERIAL_FIELDS(X)
#undef X
  return d;
}
/// A Material from a dict of some of its fields (the rest: the paper's values); unknown keys
/// are an error naming them.
Material material_from(py::handle h) {
  Material m;
  if (h.is_none()) return m;
  for (auto [k, v] : py::cast<py::dict>(h)) {
    const auto key = py::cast<std::string>(k);
    if (key == "law") {
      m.law = py::cast<std::string>(v);
      continue;
    }
    bool known = false;
#define X(f)                           \
  if (key == #f) {                     \
    m.f = py::cast<double>(v);         \
    known = true;                      \
  }
    GRANMIX_MATERIAL_FIELDS(X)
#undef X
    if (!known) throw std::invalid_argument("material: unknown key '" + key + "'");
  }
  m.validate();
  return m;
}

py::dict snapshot_dict(const Snapshot& s) {
  py::dict d;
  d["position"] = vec3_array(s.position);
  d["radius"] = array_of(s.radius);
  d["species"] = array_of(s.species);
  d["velocity"] = vec3_array(s.velocity);
  d["box"] = vec3_array({s.box.lengths()}).attr("reshape")(3);
  d["material"] = material_dict(s.material);
  d["time"] = s.time;
  d["step"] = s.step;
  d["stage"] = s.stage;
  py::dict attrs;
  for (const auto& [k, v] : s.attributes) attrs[py::str(k)] = v;
  d["attributes"] = attrs;
  return d;
}

/// A Snapshot from a dict with position (N, 3), radius (N) and box (3), optionally species
/// (default 0), velocity, material, time, step, stage and attributes; validated.
Snapshot snapshot_from_dict(const py::dict& d) {
  static const char* known[] = {"position", "radius", "species", "velocity", "box", "material",
                                "time",     "step",   "stage",   "attributes"};
  for (auto [k, v] : d) {
    const auto key = py::cast<std::string>(k);
    bool ok = false;
    for (const char* n : known) ok = ok || key == n;
    if (!ok) throw std::invalid_argument("snapshot: unknown key '" + key + "'");
  }
  for (const char* need : {"position", "radius", "box"})
    if (!d.contains(need)) throw std::invalid_argument(std::string("snapshot: '") + need + "' is missing");
  Snapshot s;
  s.position = vec3_list(d["position"], "snapshot position");
  s.radius = list_of<double>(d["radius"], "snapshot radius");
  const auto L = list_of<double>(d["box"], "snapshot box");
  if (L.size() != 3) throw std::invalid_argument("snapshot box: must hold the 3 edge lengths (m)");
  s.box = Box({L[0], L[1], L[2]});
  s.species = d.contains("species") && !d["species"].is_none() ? list_of<std::int32_t>(d["species"], "snapshot species")
                                                               : std::vector<std::int32_t>(s.position.size(), 0);
  if (d.contains("velocity") && !d["velocity"].is_none()) s.velocity = vec3_list(d["velocity"], "snapshot velocity");
  if (d.contains("material")) s.material = material_from(d["material"]);
  if (d.contains("time")) s.time = py::cast<double>(d["time"]);
  if (d.contains("step")) s.step = py::cast<std::int64_t>(d["step"]);
  if (d.contains("stage")) s.stage = py::cast<std::string>(d["stage"]);
  if (d.contains("attributes"))
    for (auto [k, v] : py::cast<py::dict>(d["attributes"])) s.attributes[py::cast<std::string>(k)] = py::cast<double>(v);
  s.validate();
  return s;
}

/// A snapshot given as a file path (str or os.PathLike) or as a dict (snapshot_from_dict);
/// `name` is what error messages call it.
Snapshot snapshot_of(py::handle h, std::string& name) {
  if (py::isinstance<py::dict>(h)) {
    name = "snapshot";
    return snapshot_from_dict(py::cast<py::dict>(h));
  }
  name = py::cast<std::string>(py::module_::import("os").attr("fspath")(h));
  py::gil_scoped_release nogil;
  return read_snapshot(name);
}

py::dict contact_table(const std::vector<Contact>& c) {
  py::array_t<std::uint32_t> i(py::ssize_t(c.size())), j(py::ssize_t(c.size()));
  py::array_t<double> o(py::ssize_t(c.size()));
  auto pi = i.mutable_unchecked<1>();
  auto pj = j.mutable_unchecked<1>();
  auto po = o.mutable_unchecked<1>();
  for (std::size_t k = 0; k < c.size(); ++k) pi(py::ssize_t(k)) = c[k].i, pj(py::ssize_t(k)) = c[k].j, po(py::ssize_t(k)) = c[k].overlap;
  py::dict d;
  d["i"] = i;
  d["j"] = j;
  d["overlap"] = o;
  return d;
}

/// JSON numbers must be finite: NaN and infinities become null (as the CLI writes them).
nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

// ------------------------------------------------------------------ commands
py::dict py_analyze(py::handle snap, const std::string& detector, int min_contacts, double stiffness, bool per_particle) {
  std::string name;
  const Snapshot s = snapshot_of(snap, name);
  nlohmann::json j;
  {
    py::gil_scoped_release nogil;
    auto d = make_detector(detector);
    const auto c = find_contacts(*d, s.box, s.position, s.radius);
    AnalysisOptions opt;
    opt.min_contacts = min_contacts;
    opt.stiffness = stiffness;
    opt.per_particle = per_particle;
    j = to_json_object(analyze_static(s, c, opt), per_particle);
    j["detector"] = detector;
  }
  return to_py(j);
}

py::dict py_contacts(py::handle snap, const std::string& detector) {
  std::string name;
  const Snapshot s = snapshot_of(snap, name);
  std::vector<Contact> c;
  {
    py::gil_scoped_release nogil;
    auto d = make_detector(detector);
    c = find_contacts(*d, s.box, s.position, s.radius);
  }
  return contact_table(c);
}

RunConfig config_of(const std::string& text, const std::string& origin, bool is_path, Check check) {
  return is_path ? load_config(text, check) : parse_config(text, origin, check);
}

/// `granmix modulus`: bulk_modulus_columns by cfg.protocol with the method chosen.
py::dict py_modulus(py::handle snap, const std::string& config, bool config_is_path, const std::string& method) {
  if (method != "linear" && method != "perturbation" && method != "both")
    throw std::invalid_argument("modulus: method must be linear | perturbation | both, not '" + method + "'");
  std::string name;
  const Snapshot s = snapshot_of(snap, name);
  nlohmann::json out;
  {
    py::gil_scoped_release nogil;
    RunConfig cfg = config_of(config, "config", config_is_path, Check::run);
    cfg.protocol.bulk_modulus = method == "both" ? "linear" : method;
    cfg.protocol.bulk_modulus_crosscheck = method == "both";
    cli::require_distinct_centres(s, name, "the bulk modulus");
    out = bulk_modulus_columns(cfg, s);
    if (method == "both" && out.contains("K_linear") && out.contains("K_perturbation"))
      out["K_rel_difference"] =
          (out["K_perturbation"].get<double>() - out["K_linear"].get<double>()) / out["K_linear"].get<double>();
    out["particles"] = s.size();
    for (auto& [k, v] : out.items())
      if (v.is_number_float() && !std::isfinite(v.get<double>())) v = nullptr;
  }
  return to_py(out);
}

/// `granmix elastic`: elastic_report by cfg.protocol with the method chosen.
py::dict py_elastic(py::handle snap, const std::string& config, bool config_is_path, const std::string& method,
                    double strain, const std::string& solver) {
  std::string name;
  const Snapshot s = snapshot_of(snap, name);
  nlohmann::json out;
  {
    py::gil_scoped_release nogil;
    const RunConfig cfg = config_of(config, "config", config_is_path, Check::run);
    cli::require_distinct_centres(s, name, "the elastic tensor");
    out = elastic_report(cfg, s, method, strain, solver);
  }
  return to_py(out);
}

#ifdef GRANMIX_HAVE_SUNDIALS
/// `granmix certify`: the KINSOL certificate and (unless modulus = false) the linear-response K.
py::dict py_certify(py::handle snap, double residual_tol, double correction_tol, double kinetic_tol, double ftol,
                    double max_step, const std::string& linear_solver, const std::string& detector, double fire_tol,
                    bool modulus, const std::string& modulus_solver, bool rattler_loads, bool polish) {
  std::string name;
  Snapshot s = snapshot_of(snap, name);
  nlohmann::json out;
  std::vector<Vec3> polished;
  {
    py::gil_scoped_release nogil;
    cli::require_distinct_centres(s, name, "the equilibrium certificate and the bulk modulus");
    if (fire_tol > 0) {
      System sys(s);
      FireOptions fo;
      fo.residual_tol = fire_tol;
      const FireResult fr = fire_relax(sys, fo);
      out["fire"] = {{"converged", fr.converged}, {"steps", fr.steps},         {"residual", num(fr.residual)},
                     {"unjammed", fr.unjammed},   {"seconds", fr.seconds}, {"precision_floor", num(fr.precision_floor)}};
      s = sys.snapshot();
    }
    CertificateOptions co;
    co.residual_tol = residual_tol;
    co.correction_tol = correction_tol;
    co.kinetic_tol = kinetic_tol;
    co.newton.ftol = ftol;
    co.newton.max_step = max_step;
    co.newton.linear_solver = linear_solver;
    co.newton.rattler_loads = rattler_loads;
    co.detector = detector;
    co.keep_positions = polish;  // the command's --polish: K then of the polished state
    const Certificate c = certify_equilibrium(s, co);
    out.update(certificate_json(c));
    if (c.converged) polished = c.positions;
    if (modulus) {
      LinearResponseOptions lo;
      lo.solver = modulus_solver;
      lo.detector = detector;
      Snapshot m = s;
      if (c.converged && !c.positions.empty()) m.position = c.positions;
      out.update(linear_modulus_json(linear_bulk_modulus(m, lo), s.material, c.passes));
    }
  }
  py::dict d = to_py(out);
  d["polished_position"] = vec3_array(polished);  // (0, 3) without polish or convergence
  return d;
}
#endif

#ifdef GRANMIX_HAVE_PORES
py::dict stats_dict(const RadiusStats& s) {
  py::dict d;
  d["count"] = s.count, d["mean"] = s.mean, d["min"] = s.min, d["max"] = s.max, d["q10"] = s.q10;
  d["q25"] = s.q25, d["q50"] = s.q50, d["q75"] = s.q75, d["q90"] = s.q90;
  return d;
}

/// `granmix pores`: the summary the command prints, with the bodies and throats as columns.
py::dict py_pores(py::handle snap, const std::string& species, bool merge, double shell, double flat_tolerance, int bins) {
  if (bins < 1) throw std::invalid_argument("pores: bins must be >= 1");
  std::string name;
  const Snapshot s = snapshot_of(snap, name);
  PoreOptions opt;
  opt.species = parse_pore_species(species);
  opt.merge = merge;
  opt.shell = shell;
  opt.flat_tolerance = flat_tolerance;
  PoreNetwork net;
  double sec = 0;
  {
    py::gil_scoped_release nogil;
    const auto t0 = std::chrono::steady_clock::now();
    net = analyze_pores(s, opt);
    sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const std::size_t nb = net.bodies.size(), nt = net.throats.size();
  std::vector<double> rb(nb), vb(nb), cvb(nb), rt(nt);
  std::vector<std::uint32_t> cb(nb), fb(nt), b0(nt), b1(nt);
  std::vector<std::uint8_t> ob(nb), ot(nt);
  std::vector<Vec3> xb(nb), xt(nt), nt_(nt);
  double void_volume = 0;
  std::size_t open_bodies = 0, open_throats = 0;
  for (std::size_t i = 0; i < nb; ++i) {
    const auto& b = net.bodies[i];
    rb[i] = b.radius, vb[i] = b.void_volume, cvb[i] = b.cell_volume, cb[i] = b.cells, ob[i] = b.open, xb[i] = b.centre;
    void_volume += b.void_volume, open_bodies += b.open;
  }
  for (std::size_t i = 0; i < nt; ++i) {
    const auto& t = net.throats[i];
    rt[i] = t.radius, fb[i] = t.facets, b0[i] = t.body[0], b1[i] = t.body[1], ot[i] = t.open, xt[i] = t.centre;
    nt_[i] = t.normal, open_throats += t.open;
  }
  double r_a = 0;
  std::size_t n_a = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.species[i] == 0) r_a += s.radius[i], ++n_a;
  const auto h = body_histogram(net, bins);
  py::dict d;
  d["species"] = species, d["merge"] = merge, d["particles"] = net.particles;
  d["bodies"] = nb, d["throats"] = nt, d["hidden"] = net.hidden;
  d["hidden_indices"] = array_of(net.hidden_indices);
  d["cells"] = net.cells, d["facets"] = net.facets, d["cells_without_sphere"] = net.cells_without_sphere;
  d["closed_bodies"] = net.closed_bodies, d["clipped_cells"] = net.clipped_cells, d["flat_cells"] = net.flat_cells;
  d["open_bodies"] = open_bodies, d["open_throats"] = open_throats;
  d["r_A"] = n_a ? r_a / double(n_a) : 0.0;
  d["body_radius"] = stats_dict(radius_stats(rb));
  d["throat_radius"] = stats_dict(radius_stats(rt));
  py::dict hist;
  hist["edges"] = array_of(h.edges), hist["number"] = array_of(h.number), hist["volume"] = array_of(h.volume);
  d["body_histogram"] = hist;
  d["void_volume"] = void_volume;
  d["void_fraction"] = void_volume / net.box_volume;
  d["shell"] = net.shell, d["image_points"] = net.image_points, d["seconds"] = sec;
  py::dict bt;
  bt["radius"] = array_of(rb), bt["centre"] = vec3_array(xb), bt["void_volume"] = array_of(vb);
  bt["cell_volume"] = array_of(cvb), bt["cells"] = array_of(cb), bt["open"] = array_of(ob);
  d["body_table"] = bt;
  py::dict tt;
  tt["radius"] = array_of(rt), tt["centre"] = vec3_array(xt), tt["normal"] = vec3_array(nt_);
  tt["body0"] = array_of(b0), tt["body1"] = array_of(b1), tt["facets"] = array_of(fb), tt["open"] = array_of(ot);
  d["throat_table"] = tt;
  return d;
}
#endif

/// `granmix run`: the protocol for one mixture into `out` (resumes a run there); the rows.
py::object py_run(const std::string& config, bool config_is_path, const std::string& out, bool progress, bool certify) {
  std::vector<nlohmann::json> rows;
  {
    py::gil_scoped_release nogil;
    (void)nlohmann::json(out).dump();  // a path JSON cannot hold fails now, not after the run
    RunOptions ro;
    ro.progress = progress;
#ifdef GRANMIX_HAVE_SUNDIALS
    if (certify) ro.certify = kinsol_certifier();
#else
    (void)certify;
#endif
    const RunConfig cfg = config_of(config, "config", config_is_path, Check::run);
    check_memory(cfg, Check::run);
    rows = run_protocol(cfg, out, ro);
  }
  return to_py(nlohmann::json(rows));
}

std::string py_config_toml(const std::string& config, bool config_is_path) {
  return to_toml(config_of(config, "config", config_is_path, Check::run));
}

// ------------------------------------------------------------------ theory
template <class F>
auto vec(F f) {
  return py::vectorize(f);
}

void add_theory(py::module_& m) {
  namespace th = granmix::theory;
  auto t = m.def_submodule("theory", "The predictions of Kumar et al. (2016), include/granmix/theory.hpp: every "
                                     "function names the paper's equation. Scalar arguments broadcast as numpy arrays.");
  t.def("beta", vec(th::beta), py::arg("n_a"), py::arg("n_b"), "Eq. betadefn: beta = N_B / (N_A + N_B).");
  t.def("nb_over_na", vec(th::nb_over_na), py::arg("beta"), "Eq. NBTratio inverted: N_B/N_A = beta/(1 - beta).");
  t.def("size_ratio", vec(th::size_ratio), py::arg("phi"), py::arg("n_a"), py::arg("n_b"),
        "Eq. radiusratio: r_B/r_A = (Phi N_A / N_B)^(1/3).");
  t.def("size_ratio_from_beta", vec(th::size_ratio_from_beta), py::arg("phi"), py::arg("beta"),
        "Eq. radiusratio: r_B/r_A = Phi^(1/3) ((1 - beta)/beta)^(1/3).");
  t.def("n_b_for", vec(th::n_b_for), py::arg("phi"), py::arg("n_a"), py::arg("size_ratio"),
        "Eq. phidefn solved for N_B: Phi N_A (r_A/r_B)^3 (not rounded).");
  t.def("beta_min", vec(th::beta_min), py::arg("phi"), "beta_min = Phi/(1 + Phi): r_B = r_A.");
  t.def("bidisperse_moments", vec([](double ra, double rb, double fb) { return th::bidisperse_moments(ra, rb, fb).r1; }),
        py::arg("r_a"), py::arg("r_b"), py::arg("f_b"),
        "<r> of a bidisperse population, f_A r_A + f_B r_B (Eq. rmomentfull); see moments().");
  t.def("moments", [](double ra, double rb, double fb) {
          const auto mo = th::bidisperse_moments(ra, rb, fb);
          return py::make_tuple(mo.r1, mo.r2, mo.r3);
        }, py::arg("r_a"), py::arg("r_b"), py::arg("f_b"), "(<r>, <r^2>, <r^3>) of a bidisperse population.");
  t.def("O1", vec([](double r1, double r2, double r3) { return th::O1({r1, r2, r3}); }), py::arg("r1"), py::arg("r2"),
        py::arg("r3"), "Eq. o1o2eqn: O_1 = <r><r^2>/<r^3>.");
  t.def("O2", vec([](double r1, double r2, double r3) { return th::O2({r1, r2, r3}); }), py::arg("r1"), py::arg("r2"),
        py::arg("r3"), "Eq. o1o2eqn: O_2 = <r^2>^3/<r^3>^2.");
  t.def("O1T", vec(th::O1T), py::arg("beta"), py::arg("size_ratio"), "Eq. o1o2eqnfull: O_1^T(beta, r_B/r_A).");
  t.def("O2T", vec(th::O2T), py::arg("beta"), py::arg("size_ratio"), "Eq. o1o2eqnfull: O_2^T(beta, r_B/r_A).");
  t.def("O1T_phi", vec(th::O1T_phi), py::arg("beta"), py::arg("phi"), "Eq. o1o2eqnfull1: O_1^T(beta, Phi).");
  t.def("O2T_phi", vec(th::O2T_phi), py::arg("beta"), py::arg("phi"), "Eq. o1o2eqnfull1: O_2^T(beta, Phi).");
  t.def("nu_c_linear", vec(th::nu_c_linear), py::arg("beta"), py::arg("beta_min"), py::arg("nu_c0") = 0.646,
        py::arg("nu_c1") = 0.682, "Eq. nuceqn: nu_c0 + (nu_c1 - nu_c0) (beta - beta_min)/(1 - beta_min).");
  t.def("fit_nu_c1", [](const Array& b, const Array& nu_c, double bmin, double nu_c0, double bmax) {
          return th::fit_nu_c1(doubles(b), doubles(nu_c), bmin, nu_c0, bmax);
        }, py::arg("beta"), py::arg("nu_c"), py::arg("beta_min"), py::arg("nu_c0") = 0.646, py::arg("beta_max") = 0.8,
        "Least-squares nu_c1 of Eq. nuceqn with nu_c0 fixed, points with beta <= beta_max (NaN skipped).");
  t.def("nu_c2", vec(th::nu_c2), py::arg("nu_c0") = 0.646, py::arg("phi") = 0.05, "Eq. nuceqn1: nu_c0 (1 + Phi).");
  t.def("minus_eps_v", vec(th::minus_eps_v), py::arg("nu"), py::arg("nu_c"), "-eps_v = ln(nu/nu_c).");
  t.def("Omega", vec(th::Omega), py::arg("r"), py::arg("mean_r"),
        "Eq. omegaapp: 2 pi (1 - sqrt(1 - (<r>/(r + <r>))^2)).");
  t.def("linear_compacity", vec(th::linear_compacity), py::arg("omega"), py::arg("coordination"),
        "Eq. compacapp: c_s = Omega C / (4 pi).");
  t.def("lambda_exact", &th::lambda_exact, "Lower bound of c_s (appendix B): 3 (1 - sqrt(3)/2).");
  t.attr("LAMBDA_FIT") = th::kLambdaFit;
  t.def("chi_fit", vec(th::chi_fit), py::arg("nu"), py::arg("nu_c"), py::arg("ra_over_rb"), py::arg("lambda_") = th::kLambdaFit,
        "Eq. csAcsB1: chi = 1 + (1/Lambda - 1)/2 [1 + erf(a (r_A/r_B - b))].");
  t.def("chi_measured", vec(th::chi_measured), py::arg("omega_a"), py::arg("c_star_a"), py::arg("omega_b"),
        py::arg("c_star_b"), "chi = Omega_B C*_B / (Omega_A C*_A) (appendix B).");
  t.def("g3", vec([](double ra, double rb, double fb, double chi) { return th::g3({ra, rb, fb}, chi); }),
        py::arg("r_a"), py::arg("r_b"), py::arg("f_b"), py::arg("chi") = 1.0, "Eq. g_3defnbi2 (chi = 1: g_3^1).");
  t.def("g_s", vec([](double ra, double rb, double fb, double chi) { return th::g_s({ra, rb, fb}, chi); }),
        py::arg("r_a"), py::arg("r_b"), py::arg("f_b"), py::arg("chi") = 1.0, "Eq. g_sdefnbi2.");
  t.def("g_p", vec([](double ra, double rb, double fb, double chi) { return th::g_p({ra, rb, fb}, chi); }),
        py::arg("r_a"), py::arg("r_b"), py::arg("f_b"), py::arg("chi") = 1.0,
        "Eq. g_pdefnbi2 with the misprint r_B^3 -> r_B fixed.");
  t.def("fv_predict", vec(th::fv_predict), py::arg("g3"), py::arg("nu_star"), py::arg("c_star"),
        "Eq. isofabriceq1: F_v = g_3 nu* C*.");
  t.def("p_predict", vec(th::p_predict), py::arg("p0"), py::arg("nu_star"), py::arg("c_star"), py::arg("nu_c"),
        py::arg("minus_eps_v"), py::arg("gamma_p") = 0.0,
        "Eq. pstarmain: p = p_0 (nu* C*/nu_c) (-eps_v) (1 - gamma_p (-eps_v)).");
  t.def("p0_from", vec(th::p0_from), py::arg("nu_c"), py::arg("g_p"), py::arg("D"), "p_0 = nu_c g_p D / (2 pi) (appendix C).");
  t.def("gamma_p_from", vec(th::gamma_p_from), py::arg("b_p"), py::arg("g_p"), py::arg("D"),
        "gamma_p = b_p D / (2 g_p) (appendix C).");
  t.def("mean_Delta_predict", vec(th::mean_Delta_predict), py::arg("D"), py::arg("nu"), py::arg("nu_c"),
        "Eq. volumefraction: <Delta_c> = D ln(nu/nu_c).");
  t.def("fit_D", [](const Array& md, const Array& nu, const Array& nu_c) {
          return th::fit_D(doubles(md), doubles(nu), doubles(nu_c));
        }, py::arg("mean_Delta"), py::arg("nu"), py::arg("nu_c"),
        "Slope through the origin of <Delta_c> against ln(nu/nu_c) (appendix C); nu <= nu_c and NaN skipped.");
  t.def("p_from_overlaps", vec(th::p_from_overlaps), py::arg("nu_star"), py::arg("c_star"), py::arg("mean_Delta"),
        py::arg("g_p"), py::arg("b_p"), "Eq. stresseqmodify3: C* nu*/(4 pi) <Delta_c> (2 g_p - b_p <Delta_c>).");
  t.attr("P0_STAR") = th::kP0Star;
  t.attr("GAMMA_P") = th::kGammaP;
  t.def("K_predict", vec(th::K_predict), py::arg("r_a"), py::arg("mean_r2"), py::arg("g_s"), py::arg("nu_star"),
        py::arg("c_star"), py::arg("nu_c"), py::arg("minus_eps_v"), py::arg("dlnFv_dx"), py::arg("p0_star") = th::kP0Star,
        py::arg("gamma_p") = th::kGammaP, "Eq. Bpredict.");
  t.def("dlnFv_dlnnu", [](const Array& nu, const Array& fv) { return th::dlnFv_dlnnu(doubles(nu), doubles(fv)); },
        py::arg("nu"), py::arg("Fv"), "d ln F_v / d ln nu along a branch (second-order finite differences).");
}

}  // namespace

PYBIND11_MODULE(_granmix, m) {
  m.doc() = "granmix: DEM of bidisperse sphere packings (C++ library); see docs/python.md";
  m.attr("__version__") = granmix::version();
#ifdef GRANMIX_HAVE_PORES
  m.attr("HAVE_PORES") = true;
#else
  m.attr("HAVE_PORES") = false;
#endif
#ifdef GRANMIX_HAVE_SUNDIALS
  m.attr("HAVE_SUNDIALS") = true;
#else
  m.attr("HAVE_SUNDIALS") = false;
#endif
  m.def("detector_names", &detector_names, "The contact detectors (brute | cells | hgrid ...).");
  m.def("read_snapshot", [](const std::string& path) {
          Snapshot s;
          {
            py::gil_scoped_release nogil;
            s = read_snapshot(path);
          }
          return snapshot_dict(s);
        }, py::arg("path"), "An HDF5 snapshot (docs/format.md) as a dict of numpy arrays.");
  m.def("write_snapshot", [](const std::string& path, const py::dict& d) {
          const Snapshot s = snapshot_from_dict(d);
          py::gil_scoped_release nogil;
          write_snapshot(path, s);
        }, py::arg("path"), py::arg("snapshot"), "Writes a snapshot dict atomically (validated first).");
  m.def("read_lammps_data", [](const std::string& path) {
          Snapshot s;
          {
            py::gil_scoped_release nogil;
            s = read_lammps_data(path);
          }
          return snapshot_dict(s);
        }, py::arg("path"), "A LAMMPS data file (atom style sphere) as a snapshot dict.");
  m.def("validate_snapshot", [](const py::dict& d) { (void)snapshot_from_dict(d); }, py::arg("snapshot"),
        "Raises ValueError naming the field when the snapshot dict breaks the contract.");
  m.def("analyze", &py_analyze, py::arg("snapshot"), py::arg("detector") = "hgrid", py::arg("min_contacts") = 4,
        py::arg("stiffness") = 0.0, py::arg("per_particle") = false);
  m.def("contacts", &py_contacts, py::arg("snapshot"), py::arg("detector") = "hgrid");
  m.def("modulus", &py_modulus, py::arg("snapshot"), py::arg("config"), py::arg("config_is_path"), py::arg("method"));
  m.def("elastic", &py_elastic, py::arg("snapshot"), py::arg("config"), py::arg("config_is_path"), py::arg("method"),
        py::arg("strain"), py::arg("solver"));
#ifdef GRANMIX_HAVE_SUNDIALS
  m.def("certify", &py_certify, py::arg("snapshot"), py::arg("residual_tol"), py::arg("correction_tol"),
        py::arg("kinetic_tol"), py::arg("ftol"), py::arg("max_step"), py::arg("linear_solver"), py::arg("detector"),
        py::arg("fire"), py::arg("modulus"), py::arg("modulus_solver"), py::arg("rattler_loads"), py::arg("polish"));
#endif
#ifdef GRANMIX_HAVE_PORES
  m.def("pores", &py_pores, py::arg("snapshot"), py::arg("species"), py::arg("merge"), py::arg("shell"),
        py::arg("flat_tolerance"), py::arg("bins"));
#endif
  m.def("run", &py_run, py::arg("config"), py::arg("config_is_path"), py::arg("out"), py::arg("progress"),
        py::arg("certify"));
  m.def("config_toml", &py_config_toml, py::arg("config"), py::arg("config_is_path"));
  m.def("read_rows_csv", [](const std::string& path) { return to_py(nlohmann::json(read_rows_csv(path))); },
        py::arg("path"), "A states.csv as a list of row dicts (numbers where they parse).");
  m.def("contact_duration", vec([](double ri, double rj, double density, double stiffness, double viscosity) {
          Material mat;
          mat.density = density, mat.stiffness = stiffness, mat.viscosity = viscosity;
          return mat.contact_duration(ri, rj);
        }), py::arg("r_i"), py::arg("r_j"), py::arg("density") = Material{}.density,
        py::arg("stiffness") = Material{}.stiffness, py::arg("viscosity") = Material{}.viscosity,
        "The linear law's contact duration t_c (s) of two spheres of radii r_i, r_j (paper, section 2).");
  add_theory(m);
}
