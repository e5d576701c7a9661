#include "granmix/config.hpp"

#include "granmix/contact_law.hpp"
#include "granmix/detector.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <toml++/toml.h>

namespace granmix {

double MixtureConfig::size_ratio() const { return std::cbrt(phi * double(n_a) / double(n_b)); }

namespace {

using Type = ConfigKey::Type;
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("config: " + what); }

/// Shortest text that reads back to the same double, for messages ("0", "1e+06", "inf").
std::string num(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// A derived quantity in a message, to 4 significant digits.
std::string approx(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

/// The same as a TOML float ("0.0", "5e+08", "0.05", "inf"). Not toml++'s writer: the shared
/// libtomlplusplus of Debian is built without <charconv> floats and writes 17 significant
/// digits (phi = 0.050000000000000003); the shortest form reads back to the same bits.
std::string toml_float(double x) {
  if (std::isnan(x)) return "nan";
  std::string s = num(x);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "n": inf
  return s;
}

/// A TOML basic string ("..."): toml++'s default would write 'literal' strings.
std::string quoted(const std::string& s) {
  std::ostringstream os;
  os << toml::toml_formatter{toml::value<std::string>(s), toml::format_flags::none};
  return os.str();
}

// Field accessors: `+` turns the captureless lambda into the function pointer ConfigKey holds.
#define GM_FIELD(path) (+[](RunConfig& c) -> auto& { return c.path; })

ConfigKey base(const char* sec, const char* name, Type type, ConfigKey::FieldRef f) {
  ConfigKey k{};
  k.section = sec;
  k.name = name;
  k.type = type;
  k.field = f;
  return k;
}
ConfigKey integer(const char* sec, const char* name, ConfigKey::FieldRef f, std::int64_t lo, std::int64_t hi,
                  const char* meaning) {
  ConfigKey k = base(sec, name, Type::integer, f);
  k.ilo = lo;
  k.ihi = hi;
  k.unit = "";
  k.meaning = meaning;
  return k;
}
ConfigKey integers(const char* sec, const char* name, ConfigKey::FieldRef f, std::int64_t lo, std::int64_t hi,
                   std::size_t max_entries, const char* meaning) {
  ConfigKey k = integer(sec, name, f, lo, hi, meaning);
  k.type = Type::integers;
  k.max_entries = max_entries;
  return k;
}
struct Interval {
  double lo, hi;
  bool lo_open, hi_open;
};
constexpr Interval closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Interval open(double lo, double hi) { return {lo, hi, true, true}; }
constexpr Interval open_closed(double lo, double hi) { return {lo, hi, true, false}; }
constexpr Interval closed_open(double lo, double hi) { return {lo, hi, false, true}; }
ConfigKey number(const char* sec, const char* name, ConfigKey::FieldRef f, Interval r, const char* unit,
                 const char* meaning) {
  ConfigKey k = base(sec, name, Type::number, f);
  k.lo = r.lo;
  k.hi = r.hi;
  k.lo_open = r.lo_open;
  k.hi_open = r.hi_open;
  k.unit = unit;
  k.meaning = meaning;
  return k;
}
ConfigKey numbers(const char* sec, const char* name, ConfigKey::FieldRef f, Interval r, std::size_t max_entries,
                  int distinct_decimals, const char* unit, const char* meaning) {
  ConfigKey k = number(sec, name, f, r, unit, meaning);
  k.type = Type::numbers;
  k.max_entries = max_entries;
  k.distinct_decimals = distinct_decimals;
  return k;
}
/// A number that may be left out (NaN: not given; to_toml writes it only when given).
ConfigKey optional_number(const char* sec, const char* name, ConfigKey::FieldRef f, Interval r, const char* meaning) {
  ConfigKey k = number(sec, name, f, r, "", meaning);
  k.optional = true;
  return k;
}
ConfigKey choice(const char* sec, const char* name, ConfigKey::FieldRef f, std::vector<std::string> choices,
                 const char* meaning) {
  ConfigKey k = base(sec, name, Type::string, f);
  k.choices = std::move(choices);
  k.unit = "";
  k.meaning = meaning;
  return k;
}
ConfigKey flag(const char* sec, const char* name, ConfigKey::FieldRef f, const char* meaning) {
  ConfigKey k = base(sec, name, Type::boolean, f);
  k.unit = "";
  k.meaning = meaning;
  return k;
}

std::vector<ConfigKey> make_keys() {
  // Ranges: physical for the material and the mixture (grains from 1 um to 10 m, soft to hard),
  // the protocol's where a value outside would skip a stage, never finish or switch a check off.
  const char* tc = "t_c(AA)";
  return {
      integer("mixture", "n_a", GM_FIELD(mixture.n_a), 1, kMaxParticles, "N_A^T, number of coarse spheres (A)"),
      integer("mixture", "n_b", GM_FIELD(mixture.n_b), 1, kMaxParticles,
              "N_B^T, number of fine spheres (B); needs n_b >= phi n_a (r_B <= r_A)"),
      number("mixture", "phi", GM_FIELD(mixture.phi), open_closed(0, 1000), "",
             "Phi = V_B / V_A, solid volume of B over A"),
      // ---- mixture by (delta, X_S) ----
      optional_number("mixture", "size_ratio", GM_FIELD(mixture.given_size_ratio), open_closed(0, 1),
                      "delta = r_B / r_A, in place of n_b: n_b = round(phi n_a / delta^3); the actual r_B/r_A "
                      "after the rounding is states.csv's size_ratio"),
      optional_number("mixture", "x_s", GM_FIELD(mixture.given_x_s), closed_open(0, 1),
                      "X_S = V_B / (V_A + V_B), the fines' share of the solid volume, in place of phi: "
                      "phi = X_S / (1 - X_S)"),
      // ---- end mixture by (delta, X_S) ----
      number("mixture", "r_a", GM_FIELD(mixture.r_a), closed(1e-6, 10), "m",
             "radius of A; r_B = r_a (phi n_a / n_b)^(1/3)"),
      integer("mixture", "seed", GM_FIELD(mixture.seed), 0, kInt64Max,
              "seed of the random gas (positions, species order, velocities)"),

      number("material", "density", GM_FIELD(material.density), closed(1, 1e5), "kg/m^3", "rho, of both species"),
      choice("material", "law", GM_FIELD(material.law), contact_law_names(),
             "normal contact law: linear (spring-dashpot, the paper's) or hertz (Hertz with Tsuji's dashpot)"),
      number("material", "stiffness", GM_FIELD(material.stiffness), closed(1e-3, 1e15), "kg/s^2",
             "k, normal spring of the linear law"),
      number("material", "viscosity", GM_FIELD(material.viscosity), closed(0, 1e12), "kg/s",
             "gamma, normal dashpot of the linear law; every contact underdamped (gamma^2 < 4 k m_ij)"),
      number("material", "hertz_stiffness", GM_FIELD(material.hertz_stiffness), closed(1, 1e16), "Pa",
             "k_h of the hertz law, f = k_h sqrt(r_eff) delta^(3/2); k_h = (4/3) E*"),
      number("material", "hertz_restitution", GM_FIELD(material.hertz_restitution), closed(0.05, 1), "",
             "e of the hertz law, the same at every impact speed (Tsuji's dashpot)"),
      number("material", "hertz_max_overlap", GM_FIELD(material.hertz_max_overlap), closed(1e-4, 0.5), "",
             "hertz law: largest overlap / smaller radius; sets dt (the stiffest contact) and stops a run beyond it"),
      number("material", "background_viscosity", GM_FIELD(material.background_viscosity), closed(0, 1e12), "kg/s",
             "gamma_b, drag -gamma_b v on every particle (translation only; rotation has none)"),
      number("material", "friction", GM_FIELD(material.friction), closed(0, 10), "",
             "mu, Coulomb friction |f_t| <= mu f_n (linear law); 0: frictionless, no rotation"),
      number("material", "tangential_stiffness", GM_FIELD(material.tangential_stiffness), closed(1e-3, 10), "",
             "k_t / k, tangential spring of a frictional contact (2/7: tangential period = normal period)"),
      number("material", "tangential_viscosity", GM_FIELD(material.tangential_viscosity), closed(0, 1e12), "kg/s",
             "gamma_t, tangential dashpot of a frictional contact"),

      choice("protocol", "preset", GM_FIELD(protocol.preset), preset_names(),
             "dt_fraction, relax_force_tol, strain_rate_tc as a measured set (docs/accuracy.md); keys given "
             "beside it win"),
      number("protocol", "nu_init", GM_FIELD(protocol.nu_init), open(0, 0.5), "",
             "volume fraction of the random gas (random insertion)"),
      number("protocol", "nu_0", GM_FIELD(protocol.nu_0), open(0, 0.95), "",
             "end of the preparation compression and of the unloading; nu_init < nu_0 < nu_max"),
      number("protocol", "nu_max", GM_FIELD(protocol.nu_max), open(0, 0.95), "", "top of the loading"),
      numbers("protocol", "nu_states", GM_FIELD(protocol.nu_states), open(0, 0.95), 1000, 4, "",
              "states captured on the unloading, each in (nu_0, nu_max], distinct at 4 decimals (run tags)"),
      number("protocol", "strain_rate_tc", GM_FIELD(protocol.strain_rate_tc), closed_open(1e-7, 0.1), "1/t_c(AA)",
             "volumetric strain rate of loading and unloading, times t_c(AA)"),
      number("protocol", "prep_rate_tc", GM_FIELD(protocol.prep_rate_tc), closed_open(1e-7, 0.1), "1/t_c(AA)",
             "strain rate of the preparation compression of the gas to nu_0, times t_c(AA)"),
      number("protocol", "randomize_tc", GM_FIELD(protocol.randomize_tc), closed(0, 1e6), tc,
             "mixing time of the gas at nu_init"),
      number("protocol", "gas_speed", GM_FIELD(protocol.gas_speed), closed(0, 1e3), "m/s",
             "initial rms speed of the gas; 0: 0.02 r_a / t_c(AA)"),
      choice("protocol", "relax_method", GM_FIELD(protocol.relax_method), {"damped", "fire"},
             "relaxation of the states: FIRE minimisation or the paper's damped dynamics"),
      number("protocol", "relax_ke_ratio", GM_FIELD(protocol.relax_ke_ratio), open(0, 1), "",
             "damped: relaxed when E_kin / E_pot is below this and the force test passes"),
      number("protocol", "relax_force_tol", GM_FIELD(protocol.relax_force_tol), open_closed(0, 0.1), "",
             "relaxed when max |F_i| / <|f_c|> is below this (FIRE: this test alone)"),
      number("protocol", "relax_max_tc", GM_FIELD(protocol.relax_max_tc), open_closed(0, 1e6), tc,
             "give up relaxing a state after this time; the state is flagged"),
      number("protocol", "relax_prep_tc", GM_FIELD(protocol.relax_prep_tc), closed(0, 1e6), tc,
             "relaxation at nu_0 after the preparation"),
      number("protocol", "dnu", GM_FIELD(protocol.dnu), open(0, 0.01), "",
             "volumetric step d nu of the perturbation bulk modulus"),
      number("protocol", "mass_scaling", GM_FIELD(protocol.mass_scaling), closed(1, 1e4), "",
             "factor on the mass of B in the quasi-static stages (1: off)"),
      number("protocol", "dt_fraction", GM_FIELD(protocol.dt_fraction), closed(1e-4, 0.2), "",
             "time step dt = dt_fraction * min t_c"),
      choice("protocol", "detector", GM_FIELD(protocol.detector), detector_names(),
             "contact detection"),
      number("protocol", "skin", GM_FIELD(protocol.skin), closed(0, 5), "r_min", "Verlet skin, in smallest radii"),
      number("protocol", "pv_every_tc", GM_FIELD(protocol.pv_every_tc), closed(0.1, 100), tc,
             "interval of the p-V samples and of the stability check"),
      flag("protocol", "remove_fines_state", GM_FIELD(protocol.remove_fines_state),
           "also measure K with every B removed (beta -> 1 limit)"),
      choice("protocol", "bulk_modulus", GM_FIELD(protocol.bulk_modulus), {"linear", "perturbation"},
             "method of column K: relax after a step dnu, or linear response"),
      flag("protocol", "bulk_modulus_crosscheck", GM_FIELD(protocol.bulk_modulus_crosscheck),
           "also compute the other method's K (its own columns)"),
      flag("protocol", "elastic_tensor", GM_FIELD(protocol.elastic_tensor),
           "record each state's linear-response elastic tensor (columns G, C11 .. C66, elastic_*)"),
      flag("protocol", "accept_polished", GM_FIELD(protocol.accept_polished),
           "replace a relaxed state by its Newton-polished one when safe (needs SUNDIALS)"),

      number("output", "trajectory_every", GM_FIELD(output.trajectory_every), closed(0, 1e6), tc,
             "record loading and unloading as trajectory.h5 (H5MD) + trajectory.xdmf, a frame at the first p-V "
             "sample after each multiple of this; 0: off"),

      integers("sweep", "n_b", GM_FIELD(sweep.n_b), 1, kMaxParticles, 10000,
               "N_B of the runs of the grid, each >= phi n_a, distinct"),
      integers("sweep", "seeds", GM_FIELD(sweep.seeds), 0, kInt64Max, 10000, "seeds of each N_B, distinct"),
      integer("sweep", "jobs", GM_FIELD(sweep.jobs), 1, 256, "runs at a time (processes)"),
      choice("sweep", "order", GM_FIELD(sweep.order), {"longest-first", "shortest-first"},
             "order of the runs: best use of the cores, or the most finished runs early"),
  };
}
#undef GM_FIELD

const char* const kSections[] = {"mixture", "material", "protocol", "output", "sweep"};

bool in_range(const ConfigKey& k, double x) {
  return std::isfinite(x) && (k.lo_open ? x > k.lo : x >= k.lo) && (k.hi_open ? x < k.hi : x <= k.hi);
}

/// "must be a finite number in [1e-06, 10] m" etc.: the second half of every range error.
std::string must(const ConfigKey& k, bool entry = false) {
  std::string s = entry ? "each entry must be " : "must be ";
  switch (k.type) {
    case Type::integer:
    case Type::integers: s += "an integer in "; break;
    case Type::number:
    case Type::numbers: s += "a finite number in "; break;
    case Type::string: s += "one of "; break;
    case Type::boolean: s += "true or false"; return s;
  }
  s += k.range_text();
  if (*k.unit) s += std::string(" ") + k.unit;
  return s;
}

void check_number(const ConfigKey& k, double x) {
  if (!in_range(k, x)) bad(k.full_name() + " = " + num(x) + ": " + must(k));
}
void check_integer(const ConfigKey& k, std::int64_t x) {
  if (x < k.ilo || x > k.ihi) bad(k.full_name() + " = " + std::to_string(x) + ": " + must(k));
}
/// Same check for a value already narrowed (validate_keys of a RunConfig built in code).
template <class I>
void check_integer_value(const ConfigKey& k, I x) {
  if constexpr (std::is_unsigned_v<I>) {
    if (x > std::uint64_t(kInt64Max)) bad(k.full_name() + " = " + std::to_string(x) + ": " + must(k));
  }
  check_integer(k, std::int64_t(x));
}
void check_string(const ConfigKey& k, const std::string& s) {
  for (const auto& c : k.choices)
    if (s == c) return;
  bad(k.full_name() + " = " + quoted(s) + ": " + must(k));
}
template <class T>
void check_list(const ConfigKey& k, const std::vector<T>& v) {
  if (v.empty()) bad(k.full_name() + ": must not be empty");
  if (v.size() > k.max_entries)
    bad(k.full_name() + ": " + std::to_string(v.size()) + " entries, at most " + std::to_string(k.max_entries));
  for (std::size_t i = 0; i < v.size(); ++i) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!in_range(k, v[i])) bad(k.full_name() + ": entry " + num(v[i]) + ": " + must(k, true));
    } else {
      if constexpr (std::is_unsigned_v<T>)
        if (v[i] > std::uint64_t(kInt64Max))
          bad(k.full_name() + ": entry " + std::to_string(v[i]) + ": " + must(k, true));
      if (std::int64_t(v[i]) < k.ilo || std::int64_t(v[i]) > k.ihi)
        bad(k.full_name() + ": entry " + std::to_string(v[i]) + ": " + must(k, true));
    }
  }
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      if constexpr (std::is_floating_point_v<T>) {
        if (v[i] == v[j]) bad(k.full_name() + ": " + num(v[i]) + " is listed twice");
        if (k.distinct_decimals >= 0) {
          char a[64], b[64];
          std::snprintf(a, sizeof a, "%.*f", k.distinct_decimals, v[i]);
          std::snprintf(b, sizeof b, "%.*f", k.distinct_decimals, v[j]);
          if (std::strcmp(a, b) == 0)
            bad(k.full_name() + ": " + num(v[j]) + " and " + num(v[i]) + " are the same state at " +
                std::to_string(k.distinct_decimals) + " decimals (" + a + ", the runs' tags): states must differ at " +
                std::to_string(k.distinct_decimals) + " decimals");
        }
      } else {
        if (v[i] == v[j]) bad(k.full_name() + ": " + std::to_string(v[i]) + " is listed twice");
      }
    }
}

void check_key(const ConfigKey& k, const RunConfig& c) {
  auto& rc = const_cast<RunConfig&>(c);  // the accessors are shared with the parser; read only here
  std::visit(
      [&](auto f) {
        auto& v = f(rc);
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          if (!(k.optional && std::isnan(v))) check_number(k, v);
        } else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, std::uint64_t>) check_integer_value(k, v);
        else if constexpr (std::is_same_v<T, std::string>) check_string(k, v);
        else if constexpr (std::is_same_v<T, bool>) {
        } else check_list(k, v);
      },
      k.field);
}

/// The text of a TOML node for messages ("1e+300", "\"x\"", "[1, 2]"). Not toml++'s formatter:
/// for an array it takes log10 of each float and casts it to size_t, undefined behaviour for a
/// float below 1 or not finite (found by fuzz_config).
void node_text(const toml::node& n, std::string& out, int depth) {
  if (out.size() > 60) return;
  if (auto* a = n.as_array()) {
    if (depth > 2) {
      out += "[...]";
      return;
    }
    out += '[';
    for (std::size_t i = 0; i < a->size() && out.size() <= 60; ++i) {
      if (i) out += ", ";
      node_text(*a->get(i), out, depth + 1);
    }
    out += ']';
  } else if (n.is_table()) {
    out += "{...}";
  } else if (auto i = n.value_exact<std::int64_t>()) {
    out += std::to_string(*i);
  } else if (auto d = n.value_exact<double>()) {
    out += num(*d);
  } else if (auto b = n.value_exact<bool>()) {
    out += *b ? "true" : "false";
  } else if (auto str = n.value_exact<std::string>()) {
    out += quoted(str->size() > 40 ? str->substr(0, 40) : *str);
  } else {
    out += "a date or time";
  }
}
std::string node_text(const toml::node& n) {
  std::string s;
  node_text(n, s, 0);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

template <class I>
I narrow_integer(const ConfigKey& k, const toml::node& n, const char* entry) {
  if (!n.is_integer()) {
    bad(k.full_name() + (*entry ? std::string(": entry ") : std::string(" = ")) + node_text(n) + ": " +
        must(k, *entry != 0) + (n.is_floating_point() ? " (written without a decimal point or exponent)" : ""));
  }
  const std::int64_t x = *n.value_exact<std::int64_t>();
  if (x < k.ilo || x > k.ihi)
    bad(k.full_name() + (*entry ? ": entry " : " = ") + std::to_string(x) + ": " + must(k, *entry != 0));
  static_assert(sizeof(I) <= sizeof(std::int64_t));
  return I(x);  // in range, and every range fits its field (the test ConfigKeys.RangesFitTheirFields)
}

double read_number(const ConfigKey& k, const toml::node& n, const char* entry) {
  if (!n.is_number())
    bad(k.full_name() + (*entry ? std::string(": entry ") : std::string(" = ")) + node_text(n) + ": " +
        must(k, *entry != 0));
  const double x = n.is_integer() ? double(*n.value_exact<std::int64_t>()) : *n.value_exact<double>();
  if (!in_range(k, x))
    bad(k.full_name() + (*entry ? ": entry " : " = ") + num(x) + ": " + must(k, *entry != 0));
  return x;
}

void read_key(const ConfigKey& k, const toml::node& n, RunConfig& c) {
  std::visit(
      [&](auto f) {
        auto& v = f(c);
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          v = read_number(k, n, "");
        } else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, std::uint64_t>) {
          v = narrow_integer<T>(k, n, "");
        } else if constexpr (std::is_same_v<T, std::string>) {
          if (!n.is_string()) bad(k.full_name() + " = " + node_text(n) + ": " + must(k));
          v = *n.value_exact<std::string>();
          check_string(k, v);
        } else if constexpr (std::is_same_v<T, bool>) {
          if (!n.is_boolean()) bad(k.full_name() + " = " + node_text(n) + ": " + must(k));
          v = *n.value_exact<bool>();
        } else {
          const toml::array* a = n.as_array();
          if (!a) bad(k.full_name() + " = " + node_text(n) + ": must be an array [...]: " + must(k, true));
          T out;
          if (a->size() > k.max_entries)
            bad(k.full_name() + ": " + std::to_string(a->size()) + " entries, at most " + std::to_string(k.max_entries));
          for (const toml::node& e : *a) {
            if constexpr (std::is_same_v<T, std::vector<double>>) out.push_back(read_number(k, e, "each"));
            else out.push_back(narrow_integer<typename T::value_type>(k, e, "each"));
          }
          check_list(k, out);
          v = std::move(out);
        }
      },
      k.field);
}

// ---- mixture by (delta, X_S) ----
/// round(phi n_a / delta^3), or the next larger count when rounding down would make r_B > r_A
/// (delta = 1: r_B = r_A, never above).
double derived_n_b(const MixtureConfig& m) {
  const double d = m.given_size_ratio;
  const double exact = m.phi * double(m.n_a) / (d * d * d);
  double nb = std::round(exact);
  if (nb >= 1 && nb < exact && std::cbrt(m.phi * double(m.n_a) / nb) > 1.0) nb = std::ceil(exact);
  return nb;
}
// ---- end mixture by (delta, X_S) ----

/// With the mixture's n_b named `nb_key` ("mixture.n_b", or "sweep.n_b" for a grid point).
void validate_relations(const RunConfig& c, const std::string& nb_key) {
  const auto& m = c.mixture;
  const std::string nb = nb_key + " = " + std::to_string(m.n_b);
  if (std::int64_t(m.n_a) + std::int64_t(m.n_b) > kMaxParticles)
    bad("mixture.n_a + " + nb_key + " = " + std::to_string(std::int64_t(m.n_a) + std::int64_t(m.n_b)) +
        ": must be at most " + std::to_string(kMaxParticles) + " particles");
  // ---- mixture by (delta, X_S): n_b and phi are the derived ones (derive_mixture) ----
  if (!std::isnan(m.given_x_s) && m.phi != m.given_x_s / (1.0 - m.given_x_s))
    bad("mixture.phi = " + num(m.phi) + " is not x_s / (1 - x_s) of mixture.x_s = " + num(m.given_x_s) +
        " (derive_mixture was not called)");
  if (!std::isnan(m.given_size_ratio) && double(m.n_b) != derived_n_b(m))
    bad("mixture.n_b = " + std::to_string(m.n_b) + " is not round(phi n_a / size_ratio^3) = " + approx(derived_n_b(m)) +
        " of mixture.size_ratio = " + num(m.given_size_ratio) + " (derive_mixture was not called)");
  // ---- end ----
  const double ratio = m.size_ratio();
  if (ratio > 1.0 + 1e-12)
    bad(nb + ": gives r_B/r_A = (phi n_a / n_b)^(1/3) = " + approx(ratio) + " > 1 (needs n_b >= phi n_a = " +
        approx(m.phi * m.n_a) + ")");
  // every pair underdamped, else t_c (the unit of every duration) is undefined
  const Material& mat = c.material;
  const double mb = mat.mass(m.r_a * ratio);
  const double mij = Material::reduced_mass(mb, mb);  // the lightest pair, the first to overdamp
  if (mat.law == LinearSpringDashpot::name && !(mat.viscosity * mat.viscosity < 4.0 * mat.stiffness * mij))
    bad("material.viscosity = " + num(mat.viscosity) + " kg/s: overdamps the contact of two B spheres (" + nb +
        "): must be below 2 sqrt(k m_BB) = " + approx(2.0 * std::sqrt(mat.stiffness * mij)) + " kg/s");
  if (mat.frictional() && mat.law != LinearSpringDashpot::name)
    bad("material.friction = " + num(mat.friction) + ": needs material.law = \"linear\" (law \"" + mat.law +
        "\" has no tangential spring)");
  const auto& p = c.protocol;
  // a frictional packing is relaxed and measured only by what models its tangential springs and
  // rotation: damped dynamics and the perturbation K (FIRE, the linear response and the KINSOL
  // certificate model frictionless contacts)
  if (mat.frictional() && p.relax_method != "damped")
    bad("material.friction = " + num(mat.friction) + ": needs protocol.relax_method = \"damped\" (FIRE relaxes "
        "without rotation and holds the tangential springs)");
  if (mat.frictional() && p.bulk_modulus != "perturbation")
    bad("material.friction = " + num(mat.friction) + ": needs protocol.bulk_modulus = \"perturbation\" (the linear "
        "response models frictionless contacts)");
  if (mat.frictional() && p.accept_polished)
    bad("material.friction = " + num(mat.friction) + ": protocol.accept_polished needs the equilibrium certificate, "
        "which models frictionless contacts");
  if (!(p.nu_init < p.nu_0))
    bad("protocol.nu_0 = " + num(p.nu_0) + ": must be above protocol.nu_init = " + num(p.nu_init));
  if (!(p.nu_0 < p.nu_max))
    bad("protocol.nu_0 = " + num(p.nu_0) + ": must be below protocol.nu_max = " + num(p.nu_max));
  for (double nu : p.nu_states)
    if (!(nu > p.nu_0 && nu <= p.nu_max))
      bad("protocol.nu_states: entry " + num(nu) + ": every state must lie in (nu_0, nu_max] = (" + num(p.nu_0) +
          ", " + num(p.nu_max) + "]");
}

/// The text toml++ is given: non-ASCII bytes in comments become spaces, elsewhere they are an
/// error, and so is a control character. toml++ 3.3 (Debian's) reaches __builtin_unreachable, undefined behaviour, on some
/// non-ASCII code points where it looks for whitespace (marzer/tomlplusplus#190, found again by
/// fuzz/fuzz_config.cpp); no key or value of a configuration needs one. A small lexer tells
/// comments from strings ("...", '...', """...""", '''...''').
std::string ascii_for_toml(const std::string& text, const std::string& origin) {
  std::string out = text;
  if (out.compare(0, 3, "\xEF\xBB\xBF") == 0) out.replace(0, 3, "   ");  // a UTF-8 byte-order mark
  enum class S { plain, comment, basic, literal, ml_basic, ml_literal } st = S::plain;
  std::size_t line = 1;
  auto starts = [&](std::size_t i, const char* p) { return text.compare(i, std::strlen(p), p) == 0; };
  // a backslash skips the next character unless it is a newline or not ASCII (checked next)
  auto escapes_ascii = [&](std::size_t i) {
    return i + 1 < text.size() && text[i + 1] != '\n' && static_cast<unsigned char>(text[i + 1]) < 0x80;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = out[i];
    if (ch == '\n') {
      ++line;
      if (st != S::ml_basic && st != S::ml_literal) st = S::plain;  // a one-line string ends (badly) here
      continue;
    }
    const auto u = static_cast<unsigned char>(ch);
    if ((u < 0x20 && ch != '\t' && ch != '\r') || u == 0x7F) {
      // TOML allows none anywhere (and toml++ 3.3 asserts there is none after '[' in a debug build)
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", unsigned(u));
      bad((origin == "config" ? "line " : origin + ":") + std::to_string(line) + ": control character " + hex +
          " (TOML allows only tab, newline and carriage return)");
    }
    if (u >= 0x80) {
      if (st == S::comment) {
        out[i] = ' ';
        continue;
      }
      bad((origin == "config" ? "line " : origin + ":") + std::to_string(line) +
          ": a non-ASCII character outside a comment (keys and values of a configuration are ASCII)");
    }
    switch (st) {
      case S::plain:
        if (ch == '#') st = S::comment;
        else if (starts(i, "\"\"\"")) st = S::ml_basic, i += 2;
        else if (starts(i, "'''")) st = S::ml_literal, i += 2;
        else if (ch == '"') st = S::basic;
        else if (ch == '\'') st = S::literal;
        break;
      case S::comment: break;
      case S::basic:
        if (ch == '\\' && escapes_ascii(i)) ++i;  // the escaped character
        else if (ch == '"') st = S::plain;
        break;
      case S::literal:
        if (ch == '\'') st = S::plain;
        break;
      case S::ml_basic:
        if (ch == '\\' && escapes_ascii(i)) ++i;
        else if (starts(i, "\"\"\"")) st = S::plain, i += 2;
        break;
      case S::ml_literal:
        if (starts(i, "'''")) st = S::plain, i += 2;
        break;
    }
  }
  return out;
}

/// Puts the origin into a validation message: "config: FILE: key = ...".
[[noreturn]] void rethrow_with_origin(const std::invalid_argument& e, const std::string& origin) {
  std::string m = e.what();
  const std::string prefix = "config: ";
  if (origin != "config" && m.compare(0, prefix.size(), prefix) == 0) m.insert(prefix.size(), origin + ": ");
  throw std::invalid_argument(m);
}

// ---- sweeps over any keys ----
/// The key a sweep may set: a known key outside [sweep], not mixture.seed (sweep.seeds gives
/// the seeds) and not a list. `where` is "sweep.grid" or "sweep.points".
const ConfigKey& sweepable_key(const std::string& full, const std::string& where) {
  for (const auto& k : config_keys()) {
    if (k.full_name() != full) continue;
    if (std::string(k.section) == "sweep")
      bad(where + ": " + full + " cannot be swept (a key of the sweep itself)");
    if (full == "mixture.seed") bad(where + ": mixture.seed cannot be swept: sweep.seeds gives the seeds of every point");
    if (full == "protocol.preset")
      bad(where + ": protocol.preset cannot be swept: sweep the settings it sets (protocol.dt_fraction, "
                  "protocol.relax_force_tol, protocol.strain_rate_tc)");
    if (k.type == Type::numbers || k.type == Type::integers)
      bad(where + ": " + full + " cannot be swept (a list; sweep its entries as separate runs instead)");
    return k;
  }
  bad(where + ": " + full + ": unknown key (granmix config --list shows them; write it as section.name, e.g. "
      "mixture.x_s)");
}

/// The TOML text of a scalar value; throws naming `what` for anything else.
std::string scalar_text(const toml::node& n, const std::string& what) {
  if (auto i = n.value_exact<std::int64_t>()) return std::to_string(*i);
  if (auto d = n.value_exact<double>()) return toml_float(*d);
  if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
  if (auto str = n.value_exact<std::string>()) return quoted(std::as_const(*str));
  bad(what + " = " + node_text(n) + ": must be a number, an integer, a string or a boolean");
}

/// The leaves of a table as (dotted name, node), in the order written: `"mixture.x_s" = ...`
/// and `mixture.x_s = ...` (a sub-table) name the same key.
void leaves(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (auto& [name, node] : t) {
    const std::string full = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (const toml::table* sub = node.as_table()) leaves(*sub, full, out);
    else out.emplace_back(full, &node);
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    const auto &sa = a.second->source().begin, &sb = b.second->source().begin;
    return std::make_pair(sa.line, sa.column) < std::make_pair(sb.line, sb.column);
  });
}

/// sweep.grid = { "mixture.x_s" = [0.1, 0.2], ... } or sweep.points = [{ ... }, ...].
void read_sweep_table(const std::string& name, const toml::node& node, SweepConfig& sw) {
  const std::string where = "sweep." + name;
  if (name == "grid") {
    const toml::table* t = node.as_table();
    if (!t || t->empty())
      bad(where + ": must be a table of keys with their values, e.g. grid = { \"mixture.x_s\" = [0.1, 0.2] }");
    std::vector<std::pair<std::string, const toml::node*>> keys;
    leaves(*t, "", keys);
    for (auto& [key, n] : keys) {
      sweepable_key(key, where);
      const toml::array* a = n->as_array();
      if (!a || a->empty()) bad(where + ": " + key + " = " + node_text(*n) + ": must be a non-empty array of values");
      std::vector<std::string> values;
      for (const toml::node& e : *a) {
        std::string v = scalar_text(e, where + ": " + key + ": entry");
        if (std::find(values.begin(), values.end(), v) != values.end())
          bad(where + ": " + key + ": " + v + " is listed twice");
        values.push_back(std::move(v));
      }
      sw.grid.emplace_back(key, std::move(values));
    }
    return;
  }
  const toml::array* a = node.as_array();
  if (!a || a->empty())
    bad(where + ": must be an array of points, e.g. points = [{ \"mixture.x_s\" = 0.1 }, { \"mixture.x_s\" = 0.3 }]");
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::table* t = a->get(i)->as_table();
    const std::string here = where + ": point " + std::to_string(i);
    if (!t || t->empty()) bad(here + ": must be a non-empty table of keys with their values");
    std::vector<std::pair<std::string, const toml::node*>> keys;
    leaves(*t, "", keys);
    std::vector<std::pair<std::string, std::string>> point;
    for (auto& [key, n] : keys) {
      sweepable_key(key, here);
      point.emplace_back(key, scalar_text(*n, here + ": " + key));
    }
    std::sort(point.begin(), point.end());
    for (std::size_t j = 0; j < sw.points.size(); ++j) {
      auto other = sw.points[j];
      std::sort(other.begin(), other.end());
      if (other == point) bad(here + " is point " + std::to_string(j) + " again");
    }
    // as written (the directory name and the table columns follow it)
    point.clear();
    for (auto& [key, n] : keys) point.emplace_back(key, scalar_text(*n, here + ": " + key));
    sw.points.push_back(std::move(point));
  }
}

/// The TOML text of sweep.grid / sweep.points (to_toml).
std::string sweep_tables_toml(const SweepConfig& sw) {
  std::string o;
  if (!sw.grid.empty()) {
    o += "grid = { ";
    for (std::size_t i = 0; i < sw.grid.size(); ++i) {
      o += (i ? ", " : "") + quoted(sw.grid[i].first) + " = [";
      for (std::size_t j = 0; j < sw.grid[i].second.size(); ++j) o += (j ? ", " : "") + sw.grid[i].second[j];
      o += "]";
    }
    o += " }\n";
  }
  if (!sw.points.empty()) {
    o += "points = [\n";
    for (const auto& p : sw.points) {
      o += "  { ";
      for (std::size_t j = 0; j < p.size(); ++j) o += (j ? ", " : "") + quoted(p[j].first) + " = " + p[j].second;
      o += " },\n";
    }
    o += "]\n";
  }
  return o;
}
// ---- end sweeps over any keys ----

// ---- mixture by (delta, X_S) ----
/// mixture.n_b and mixture.phi hold the derived values when size_ratio and x_s are given:
/// to_toml writes the keys given, not their derived values (n_b when neither is given).
bool derived_key(const ConfigKey& k, const RunConfig& c) {
  const std::string f = k.full_name();
  return (f == "mixture.n_b" && !std::isnan(c.mixture.given_size_ratio)) ||
         (f == "mixture.phi" && !std::isnan(c.mixture.given_x_s)) || (f == "sweep.n_b" && !c.sweep.n_b_grid());
}
// ---- end mixture by (delta, X_S) ----

}  // namespace

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = make_keys();
  return keys;
}

const char* ConfigKey::type_name() const {
  switch (type) {
    case Type::integer: return "integer";
    case Type::number: return "number";
    case Type::string: return "string";
    case Type::boolean: return "boolean";
    case Type::numbers: return "numbers";
    case Type::integers: return "integers";
  }
  return "?";
}

std::string ConfigKey::range_text() const {
  switch (type) {
    case Type::integer:
    case Type::integers: return "[" + std::to_string(ilo) + ", " + std::to_string(ihi) + "]";
    case Type::number:
    case Type::numbers: return (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
    case Type::string: {
      std::string s;
      for (std::size_t i = 0; i < choices.size(); ++i)
        s += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + ("\"" + choices[i] + "\"");
      return s;
    }
    case Type::boolean: return "true or false";
  }
  return "";
}

std::string ConfigKey::value_text(const RunConfig& c) const {
  auto& rc = const_cast<RunConfig&>(c);
  if (optional)
    if (const auto* f = std::get_if<Field<double>>(&field); f && std::isnan((*f)(rc))) return "(not given)";
  std::ostringstream os;
  auto one = [&](const auto& x) {
    using T = std::decay_t<decltype(x)>;
    if constexpr (std::is_same_v<T, double>) os << toml_float(x);
    else if constexpr (std::is_same_v<T, bool>) os << toml::value<bool>(x);
    else if constexpr (std::is_same_v<T, std::string>) os << quoted(x);
    else if constexpr (std::is_same_v<T, int>) os << toml::value<std::int64_t>(x);
    else os << std::to_string(x);  // uint64: every valid one is a TOML integer, an invalid one is shown
  };
  std::visit(
      [&](auto f) {
        const auto& v = f(rc);
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::vector<double>> || std::is_same_v<T, std::vector<int>> ||
                      std::is_same_v<T, std::vector<std::uint64_t>>) {
          os << '[';
          for (std::size_t i = 0; i < v.size(); ++i) {
            if (i) os << ", ";
            one(v[i]);
          }
          os << ']';
        } else {
          one(v);
        }
      },
      field);
  return os.str();
}

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> n{"paper", "fast", "draft"};
  return n;
}

void preset_protocol(const std::string& name, ProtocolConfig& p) {
  // the values and their measured shifts and speed-ups: docs/accuracy.md, "Presets"
  const ProtocolConfig paper;
  if (name == "paper") {
    p.dt_fraction = paper.dt_fraction;  // t_c / 50
    p.relax_force_tol = paper.relax_force_tol;
    p.strain_rate_tc = paper.strain_rate_tc;
  } else if (name == "fast") {
    p.dt_fraction = 0.1;  // t_c / 10
    p.relax_force_tol = 1e-4;
    p.strain_rate_tc = paper.strain_rate_tc;
  } else if (name == "draft") {
    p.dt_fraction = 0.1;
    p.relax_force_tol = 1e-4;
    p.strain_rate_tc = 4e-4;
  } else {
    bad("protocol.preset = \"" + name + "\": unknown (\"paper\", \"fast\" or \"draft\")");
  }
  p.preset = name;
}

RunConfig parse_config(const std::string& text, const std::string& origin, Check check) {
  toml::table root;
  try {
    root = toml::parse(ascii_for_toml(text, origin), origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << "config: " << origin << ":" << e.source().begin.line << ": " << e.description();
    throw std::invalid_argument(os.str());
  }
  const std::string where = origin == "config" ? "" : origin;
  auto at = [&](const toml::node& n) {
    const auto line = n.source().begin.line;
    return where + (line ? (where.empty() ? "line " : ":") + std::to_string(line) : std::string()) + ": ";
  };
  RunConfig c;
  c.source_text = text;
  for (auto& [name, node] : root) {
    bool known = false;
    for (const char* s : kSections) known = known || name.str() == s;
    if (!known)
      bad(at(node) + std::string(name.str()) +
          ": unknown section or key (expected [mixture], [material], [protocol], [sweep])");
    if (!node.is_table()) bad(at(node) + std::string(name.str()) + ": must be a table [" + std::string(name.str()) + "]");
  }
  const auto& keys = config_keys();
  // a preset first: the keys given beside it replace its values (an unknown name is the
  // error of its key, below)
  if (auto name = root["protocol"]["preset"].value_exact<std::string>()) {
    const auto& names = preset_names();
    if (std::find(names.begin(), names.end(), *name) != names.end()) preset_protocol(*name, c.protocol);
  }
  for (const char* s : kSections) {
    const toml::table* tbl = root[s].as_table();
    if (!tbl) continue;
    if (std::string(s) == "sweep") c.has_sweep_section = true;
    for (auto& [name, node] : *tbl) {
      // ---- sweeps over any keys ----
      if (std::string(s) == "sweep" && (name.str() == "grid" || name.str() == "points")) {
        try {
          read_sweep_table(std::string(name.str()), node, c.sweep);
        } catch (const std::invalid_argument& e) {
          std::string m = e.what();
          m.insert(std::strlen("config: "), at(node));
          throw std::invalid_argument(m);
        }
        continue;
      }
      // ---- end sweeps over any keys ----
      const ConfigKey* key = nullptr;
      for (const auto& k : keys)
        if (s == std::string(k.section) && name.str() == k.name) key = &k;
      if (!key) bad(at(node) + s + "." + std::string(name.str()) + ": unknown key (granmix config --list shows them)");
      try {
        read_key(*key, node, c);
      } catch (const std::invalid_argument& e) {
        std::string m = e.what();
        m.insert(std::strlen("config: "), at(node));
        throw std::invalid_argument(m);
      }
    }
  }
  try {
    // ---- mixture by (delta, X_S), sweeps over any keys: one way per quantity ----
    auto given = [&](const char* sec, const char* key) { return bool(root[sec][key]); };
    if (given("mixture", "n_b") && given("mixture", "size_ratio"))
      bad("mixture.n_b and mixture.size_ratio are both given: give one (size_ratio derives n_b = round(phi n_a / "
          "size_ratio^3))");
    if (given("mixture", "phi") && given("mixture", "x_s"))
      bad("mixture.phi and mixture.x_s are both given: give one (x_s derives phi = x_s / (1 - x_s))");
    if (given("sweep", "grid") && given("sweep", "points"))
      bad("sweep.grid and sweep.points are both given: give one (a grid, or the list of its points)");
    for (const char* g : {"grid", "points"})
      if (given("sweep", "n_b") && given("sweep", g))
        bad(std::string("sweep.n_b and sweep.") + g + " are both given: give one (put mixture.n_b into sweep." + g +
            ")");
    derive_mixture(c);
    // ---- end ----
    // the grid of a sweep is given, not the paper's by default
    if (check == Check::sweep && c.has_sweep_section && !root["sweep"]["n_b"] && c.sweep.n_b_grid())
      bad("sweep.n_b: missing: granmix sweep needs the grid, e.g. n_b = [50, 400] (or sweep.grid, sweep.points)");
    switch (check) {
      case Check::keys: validate_keys(c); break;
      case Check::run: validate_run(c); break;
      case Check::sweep: validate_sweep(c); break;
    }
  } catch (const std::invalid_argument& e) {
    rethrow_with_origin(e, origin);
  }
  return c;
}

RunConfig load_config(const std::string& path, Check check) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) bad(path + ": no such file");
  if (fs::is_directory(st)) bad(path + " is a directory, not a configuration file");
  if (!fs::is_regular_file(st)) bad(path + " is not a regular file");
  // a configuration is a few kB: refuse to read a large file whole
  constexpr std::uintmax_t kMaxBytes = 16u << 20;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) bad(path + ": cannot read its size: " + ec.message());
  if (size > kMaxBytes)
    bad(path + " is " + std::to_string(size) + " bytes: too large for a configuration file (at most " +
        std::to_string(kMaxBytes) + ")");
  std::ifstream in(path, std::ios::binary);
  if (!in) bad("cannot read " + path + ": " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) bad("cannot read " + path + ": " + std::strerror(errno));
  return parse_config(ss.str(), path, check);
}

void validate_keys(const RunConfig& c) {
  for (const auto& k : config_keys()) check_key(k, c);
}

void validate_run(const RunConfig& c) {
  validate_keys(c);
  validate_relations(c, "mixture.n_b");
}

void validate_sweep(const RunConfig& c) {
  validate_keys(c);
  if (!c.has_sweep_section)
    bad("[sweep]: missing: granmix sweep needs a [sweep] table with the grid, e.g. n_b = [50, 400] (an empty grid "
        "would run the paper's)");
  // every run of the grid as the sweep writes it (sweep.cpp: the point's keys and the seed replaced)
  RunConfig base = c;
  base.mixture.seed = c.sweep.seeds.front();
  // ---- sweeps over any keys ----
  const auto points = sweep_settings(c.sweep);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (c.sweep.n_b_grid()) {
      validate_relations(with_settings(base, points[i]), "sweep.n_b");
      continue;
    }
    const std::string which = "sweep point " + std::to_string(i) + " (" + settings_text(points[i]) + "): ";
    try {
      const RunConfig run = with_settings(base, points[i]);
      validate_keys(run);
      validate_relations(run, "mixture.n_b");
    } catch (const std::invalid_argument& e) {
      std::string m = e.what();
      m.insert(std::strlen("config: "), which);
      throw std::invalid_argument(m);
    }
  }
  // ---- end sweeps over any keys ----
}

// ---- mixture by (delta, X_S) ----
void derive_mixture(RunConfig& c) {
  auto& m = c.mixture;
  if (!std::isnan(m.given_x_s)) {
    const double x = m.given_x_s;
    if (!(x > 0))
      bad("mixture.x_s = " + num(x) + ": no fines (phi = 0); a mixture needs X_S > 0 (at least one fine sphere)");
    const double phi = x / (1.0 - x);
    if (!(phi <= 1000))
      bad("mixture.x_s = " + num(x) + ": gives phi = x_s / (1 - x_s) = " + approx(phi) +
          ", above mixture.phi's range (0, 1000]: x_s must be at most 0.999");
    m.phi = phi;
  }
  if (!std::isnan(m.given_size_ratio)) {
    const std::string from = "mixture.size_ratio = " + num(m.given_size_ratio) + " with " +
                             (std::isnan(m.given_x_s) ? "mixture.phi = " + num(m.phi) : "mixture.x_s = " + num(m.given_x_s)) +
                             " and mixture.n_a = " + std::to_string(m.n_a);
    const double nb = derived_n_b(m);
    if (!(nb >= 1))
      bad(from + " gives n_b = round(phi n_a / size_ratio^3) = " + approx(nb) +
          ": needs at least 1 fine sphere (raise phi (x_s) or n_a, or lower size_ratio)");
    if (!(nb + double(m.n_a) <= double(kMaxParticles)))
      bad(from + " gives n_b = round(phi n_a / size_ratio^3) = " + approx(nb) + ": mixture.n_a + n_b must be at most " +
          std::to_string(kMaxParticles) + " particles (raise size_ratio, or lower phi (x_s) or n_a)");
    m.n_b = int(nb);
  }
}
// ---- end mixture by (delta, X_S) ----

// ---- sweeps over any keys ----
std::vector<SweepSettings> sweep_settings(const SweepConfig& s) {
  std::vector<SweepSettings> out;
  if (!s.points.empty()) {
    for (const auto& p : s.points) {
      SweepSettings one;
      for (const auto& [k, v] : p) one.push_back({k, v});
      out.push_back(std::move(one));
    }
    return out;
  }
  if (s.grid.empty()) {
    for (int nb : s.n_b) out.push_back({{"mixture.n_b", std::to_string(nb)}});
    return out;
  }
  // the product, the last key varying fastest
  std::vector<std::size_t> at(s.grid.size(), 0);
  for (;;) {
    SweepSettings one;
    for (std::size_t i = 0; i < s.grid.size(); ++i) one.push_back({s.grid[i].first, s.grid[i].second[at[i]]});
    out.push_back(std::move(one));
    std::size_t i = s.grid.size();
    while (i > 0 && ++at[i - 1] == s.grid[i - 1].second.size()) at[--i] = 0;
    if (i == 0) break;
  }
  return out;
}

std::string settings_text(const SweepSettings& s) {
  std::string t;
  for (const auto& x : s) t += (t.empty() ? "" : ", ") + x.key + " = " + x.value;
  return t;
}

RunConfig with_settings(const RunConfig& c, const SweepSettings& s) {
  RunConfig r = c;
  std::set<std::string> set;
  for (const auto& x : s) {
    const ConfigKey& k = sweepable_key(x.key, "sweep");
    if (!set.insert(x.key).second) bad("sweep: " + x.key + " is set twice in one point");
    toml::table t;
    try {
      t = toml::parse("v = " + x.value);
    } catch (const toml::parse_error&) {
      bad("sweep: " + x.key + " = " + x.value + ": not a TOML value");
    }
    read_key(k, *t.get("v"), r);
  }
  auto both = [&](const char* a, const char* b) {
    if (set.count(a) && set.count(b)) bad(std::string("sweep: ") + a + " and " + b + " are both set in one point: set one");
  };
  both("mixture.n_b", "mixture.size_ratio");
  both("mixture.phi", "mixture.x_s");
  // a point's way of giving a quantity replaces the file's
  if (set.count("mixture.n_b")) r.mixture.given_size_ratio = std::numeric_limits<double>::quiet_NaN();
  if (set.count("mixture.phi")) r.mixture.given_x_s = std::numeric_limits<double>::quiet_NaN();
  derive_mixture(r);
  return r;
}
// ---- end sweeps over any keys ----

std::string to_toml(const RunConfig& c) {
  std::string o;
  const char* section = nullptr;
  for (const auto& k : config_keys()) {
    if (!section || std::strcmp(section, k.section) != 0) {
      o += std::string(section ? "\n" : "") + "[" + k.section + "]\n";
      section = k.section;
    }
    // ---- mixture by (delta, X_S), sweeps over any keys: the keys given, not derived ones ----
    const bool unset = k.optional && k.value_text(c) == "(not given)";
    if (!unset && !derived_key(k, c)) o += std::string(k.name) + " = " + k.value_text(c) + "\n";
    // ---- end ----
  }
  // sweep.grid, sweep.points at the end of [sweep] (the last section)
  if (section && std::strcmp(section, "sweep") == 0) o += sweep_tables_toml(c.sweep);
  return o;
}

std::vector<std::string> differing_keys(const RunConfig& a, const RunConfig& b, bool with_sweep) {
  std::vector<std::string> d;
  for (const auto& k : config_keys()) {
    if (!with_sweep && std::string(k.section) == "sweep") continue;
    if (k.value_text(a) != k.value_text(b)) d.push_back(k.full_name());
  }
  return d;
}

}  // namespace granmix
