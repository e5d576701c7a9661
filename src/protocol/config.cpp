#include "granmix/config.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

namespace granmix {

double MixtureConfig::size_ratio() const { return std::cbrt(phi * double(n_a) / double(n_b)); }

namespace {

[[noreturn]] void bad(const std::string& key, const std::string& why) {
  throw std::invalid_argument("config: " + key + ": " + why);
}

struct Reader {
  const toml::table& root;
  std::string section;
  const toml::table* tbl = nullptr;
  std::set<std::string> seen;

  Reader(const toml::table& r, const std::string& s) : root(r), section(s) {
    if (auto* node = root.get(s)) {
      tbl = node->as_table();
      if (!tbl) bad(s, "must be a table [" + s + "]");
    }
  }
  std::string key(const std::string& k) const { return section + "." + k; }
  const toml::node* get(const std::string& k) {
    seen.insert(k);
    return tbl ? tbl->get(k) : nullptr;
  }
  void number(const std::string& k, double& v) {
    if (auto* n = get(k)) {
      if (auto d = n->value<double>()) v = *d;
      else bad(key(k), "must be a number");
    }
  }
  template <class I>
  void integer(const std::string& k, I& v) {
    if (auto* n = get(k)) {
      if (!n->is_integer()) bad(key(k), "must be an integer");
      const auto x = n->value<std::int64_t>().value();
      if (x < 0) bad(key(k), "must be >= 0");
      v = I(x);
    }
  }
  void string(const std::string& k, std::string& v) {
    if (auto* n = get(k)) {
      if (auto s = n->value<std::string>()) v = *s;
      else bad(key(k), "must be a string");
    }
  }
  void boolean(const std::string& k, bool& v) {
    if (auto* n = get(k)) {
      if (!n->is_boolean()) bad(key(k), "must be true or false");
      v = n->value<bool>().value();
    }
  }
  template <class T>
  void list(const std::string& k, std::vector<T>& v) {
    if (auto* n = get(k)) {
      auto* a = n->as_array();
      if (!a) bad(key(k), "must be an array");
      std::vector<T> out;
      for (auto& e : *a) {
        if constexpr (std::is_floating_point_v<T>) {
          auto d = e.value<double>();
          if (!d) bad(key(k), "must be an array of numbers");
          out.push_back(*d);
        } else {
          if (!e.is_integer()) bad(key(k), "must be an array of integers");
          const auto x = e.value<std::int64_t>().value();
          if (x < 0) bad(key(k), "entries must be >= 0");
          out.push_back(T(x));
        }
      }
      v = out;
    }
  }
  void finish() {
    if (!tbl) return;
    for (auto& [k, _] : *tbl)
      if (!seen.count(std::string(k.str()))) bad(key(std::string(k.str())), "unknown key");
  }
};

}  // namespace

RunConfig parse_config(const std::string& text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << "config: " << origin << ":" << e.source().begin.line << ": " << e.description();
    throw std::invalid_argument(os.str());
  }
  static const std::set<std::string> sections{"mixture", "material", "protocol", "sweep"};
  for (auto& [k, _] : root)
    if (!sections.count(std::string(k.str())))
      bad(std::string(k.str()), "unknown section or key (expected [mixture], [material], [protocol], [sweep])");
  RunConfig c;
  c.source_text = text;
  {
    Reader r(root, "mixture");
    r.integer("n_a", c.mixture.n_a);
    r.integer("n_b", c.mixture.n_b);
    r.number("phi", c.mixture.phi);
    r.number("r_a", c.mixture.r_a);
    r.integer("seed", c.mixture.seed);
    r.finish();
  }
  {
    Reader r(root, "material");
    r.number("density", c.material.density);
    r.number("stiffness", c.material.stiffness);
    r.number("viscosity", c.material.viscosity);
    r.number("background_viscosity", c.material.background_viscosity);
    r.finish();
  }
  {
    auto& p = c.protocol;
    Reader r(root, "protocol");
    r.number("nu_init", p.nu_init);
    r.number("nu_0", p.nu_0);
    r.number("nu_max", p.nu_max);
    r.list("nu_states", p.nu_states);
    r.number("strain_rate_tc", p.strain_rate_tc);
    r.number("prep_rate_tc", p.prep_rate_tc);
    r.number("randomize_tc", p.randomize_tc);
    r.number("gas_speed", p.gas_speed);
    r.string("relax_method", p.relax_method);
    r.number("relax_ke_ratio", p.relax_ke_ratio);
    r.number("relax_force_tol", p.relax_force_tol);
    r.number("relax_max_tc", p.relax_max_tc);
    r.number("relax_prep_tc", p.relax_prep_tc);
    r.number("dnu", p.dnu);
    r.number("mass_scaling", p.mass_scaling);
    r.number("dt_fraction", p.dt_fraction);
    r.string("detector", p.detector);
    r.number("skin", p.skin);
    r.number("pv_every_tc", p.pv_every_tc);
    r.boolean("remove_fines_state", p.remove_fines_state);
    r.string("bulk_modulus", p.bulk_modulus);
    r.boolean("bulk_modulus_crosscheck", p.bulk_modulus_crosscheck);
    r.boolean("accept_polished", p.accept_polished);
    r.finish();
  }
  {
    Reader r(root, "sweep");
    r.list("n_b", c.sweep.n_b);
    r.list("seeds", c.sweep.seeds);
    r.integer("jobs", c.sweep.jobs);
    r.string("order", c.sweep.order);
    r.finish();
  }
  validate(c);
  return c;
}

RunConfig load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("config: cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

void validate(const RunConfig& c) {
  const auto& m = c.mixture;
  if (m.n_a < 1) bad("mixture.n_a", "must be >= 1");
  if (m.n_b < 1) bad("mixture.n_b", "must be >= 1 (N_B = phi N_A gives the monodisperse reference)");
  if (!(m.phi > 0 && m.phi < 1)) bad("mixture.phi", "must be in (0, 1)");
  if (!(m.r_a > 0)) bad("mixture.r_a", "must be > 0");
  if (m.size_ratio() > 1.0 + 1e-12)
    bad("mixture.n_b", "gives r_B/r_A = " + std::to_string(m.size_ratio()) + " > 1 (need n_b >= phi n_a)");
  try {
    c.material.validate();
  } catch (const std::exception& e) {
    bad("material", e.what());
  }
  const auto& p = c.protocol;
  if (!(p.nu_init > 0 && p.nu_init < 0.5)) bad("protocol.nu_init", "must be in (0, 0.5) for random insertion");
  if (!(p.nu_0 > p.nu_init && p.nu_0 < p.nu_max)) bad("protocol.nu_0", "must lie between nu_init and nu_max");
  if (!(p.nu_max < 0.95)) bad("protocol.nu_max", "must be < 0.95");
  if (p.nu_states.empty()) bad("protocol.nu_states", "must not be empty");
  for (double nu : p.nu_states)
    if (!(nu > p.nu_0 && nu <= p.nu_max + 1e-12))
      bad("protocol.nu_states", "every state must lie in (nu_0, nu_max] = (" + std::to_string(p.nu_0) + ", " +
                                    std::to_string(p.nu_max) + "]");
  if (!(p.strain_rate_tc > 0 && p.strain_rate_tc < 0.1)) bad("protocol.strain_rate_tc", "must be in (0, 0.1)");
  if (!(p.prep_rate_tc > 0 && p.prep_rate_tc < 0.1)) bad("protocol.prep_rate_tc", "must be in (0, 0.1)");
  if (!(p.randomize_tc >= 0)) bad("protocol.randomize_tc", "must be >= 0");
  if (!(p.gas_speed >= 0)) bad("protocol.gas_speed", "must be >= 0");
  if (p.relax_method != "damped" && p.relax_method != "fire")
    bad("protocol.relax_method", "must be \"damped\" or \"fire\"");
  if (!(p.relax_ke_ratio > 0)) bad("protocol.relax_ke_ratio", "must be > 0");
  if (!(p.relax_force_tol > 0)) bad("protocol.relax_force_tol", "must be > 0");
  if (!(p.relax_max_tc > 0)) bad("protocol.relax_max_tc", "must be > 0");
  if (!(p.relax_prep_tc >= 0)) bad("protocol.relax_prep_tc", "must be >= 0");
  if (!(p.dnu > 0 && p.dnu < 0.01)) bad("protocol.dnu", "must be in (0, 0.01)");
  if (!(p.mass_scaling >= 1)) bad("protocol.mass_scaling", "must be >= 1 (1 = off)");
  if (!(p.dt_fraction > 0 && p.dt_fraction <= 0.2)) bad("protocol.dt_fraction", "must be in (0, 0.2]");
  if (p.detector != "hgrid" && p.detector != "cells" && p.detector != "hgrid-topdown" && p.detector != "brute")
    bad("protocol.detector", "must be hgrid, cells, hgrid-topdown or brute");
  if (!(p.skin >= 0 && p.skin <= 5)) bad("protocol.skin", "must be in [0, 5]");
  if (!(p.pv_every_tc > 0)) bad("protocol.pv_every_tc", "must be > 0");
  if (p.bulk_modulus != "linear" && p.bulk_modulus != "perturbation")
    bad("protocol.bulk_modulus", "must be \"linear\" or \"perturbation\"");
  if (c.sweep.n_b.empty()) bad("sweep.n_b", "must not be empty");
  for (int nb : c.sweep.n_b)
    if (nb < 1 || std::cbrt(m.phi * m.n_a / nb) > 1.0 + 1e-12)
      bad("sweep.n_b", "entry " + std::to_string(nb) + " gives r_B/r_A > 1 (need n_b >= phi n_a)");
  if (c.sweep.seeds.empty()) bad("sweep.seeds", "must not be empty");
  if (c.sweep.jobs < 1) bad("sweep.jobs", "must be >= 1");
  if (c.sweep.order != "longest-first" && c.sweep.order != "shortest-first")
    bad("sweep.order", "must be \"longest-first\" or \"shortest-first\"");
}

std::string to_toml(const RunConfig& c) {
  std::ostringstream o;
  o.precision(17);
  auto list = [&](const auto& v) {
    o << '[';
    for (std::size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
    o << "]\n";
  };
  const auto& m = c.mixture;
  o << "[mixture]\nn_a = " << m.n_a << "\nn_b = " << m.n_b << "\nphi = " << m.phi << "\nr_a = " << m.r_a
    << "\nseed = " << m.seed << "\n\n";
  const auto& t = c.material;
  o << "[material]\ndensity = " << t.density << "\nstiffness = " << t.stiffness << "\nviscosity = " << t.viscosity
    << "\nbackground_viscosity = " << t.background_viscosity << "\n\n";
  const auto& p = c.protocol;
  o << "[protocol]\nnu_init = " << p.nu_init << "\nnu_0 = " << p.nu_0 << "\nnu_max = " << p.nu_max << "\nnu_states = ";
  list(p.nu_states);
  o << "strain_rate_tc = " << p.strain_rate_tc << "\nprep_rate_tc = " << p.prep_rate_tc
    << "\nrandomize_tc = " << p.randomize_tc << "\ngas_speed = " << p.gas_speed << "\nrelax_method = \""
    << p.relax_method << "\"\nrelax_ke_ratio = " << p.relax_ke_ratio << "\nrelax_force_tol = " << p.relax_force_tol
    << "\nrelax_max_tc = " << p.relax_max_tc << "\nrelax_prep_tc = " << p.relax_prep_tc << "\ndnu = " << p.dnu
    << "\nmass_scaling = " << p.mass_scaling << "\ndt_fraction = " << p.dt_fraction << "\ndetector = \""
    << p.detector << "\"\nskin = " << p.skin << "\npv_every_tc = " << p.pv_every_tc
    << "\nremove_fines_state = " << (p.remove_fines_state ? "true" : "false") << "\nbulk_modulus = \""
    << p.bulk_modulus << "\"\nbulk_modulus_crosscheck = " << (p.bulk_modulus_crosscheck ? "true" : "false")
    << "\naccept_polished = " << (p.accept_polished ? "true" : "false") << "\n\n";
  o << "[sweep]\nn_b = ";
  list(c.sweep.n_b);
  o << "seeds = ";
  list(c.sweep.seeds);
  o << "jobs = " << c.sweep.jobs << "\norder = \"" << c.sweep.order << "\"\n";
  return o.str();
}

}  // namespace granmix
