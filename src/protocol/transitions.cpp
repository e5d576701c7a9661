#include "granmix/transitions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <tuple>

using nlohmann::json;

namespace granmix {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool has_number(const json& r, const char* k) { return r.contains(k) && r[k].is_number(); }
double number(const json& r, const char* k) { return has_number(r, k) ? r[k].get<double>() : kNaN; }
json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
std::string g(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

}  // namespace

TransitionPoint threshold_crossing(std::vector<json> rows, const std::string& column, double threshold) {
  const char* col = column.c_str();
  std::erase_if(rows, [&](const json& r) {
    return !has_number(r, "nu") || !has_number(r, "nu_star") || !has_number(r, col) || std::isnan(number(r, col));
  });
  std::sort(rows.begin(), rows.end(), [](const json& a, const json& b) { return number(a, "nu") > number(b, "nu"); });
  TransitionPoint out{kNaN, kNaN, ""};
  if (rows.empty()) {
    out.note = column + ": no state has it";
    return out;
  }
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double a = number(rows[i - 1], col), b = number(rows[i], col);
    if (a >= threshold && b < threshold) {
      const double t = (a - threshold) / (a - b);
      const double nu_above = number(rows[i - 1], "nu");
      out.nu = nu_above + t * (number(rows[i], "nu") - nu_above);
      // the network of the denser state at the crossing's volume: nu* scales as 1/V like nu
      // (interpolating nu* towards a state without a network, nu* = 0, would mean nothing)
      out.nu_star = number(rows[i - 1], "nu_star") * out.nu / nu_above;
      return out;
    }
  }
  const double densest = number(rows.front(), col), loosest = number(rows.back(), col);
  if (densest < threshold)
    out.note = column + " = " + g(densest) + " < " + g(threshold) + " already at the densest state (nu = " +
               g(number(rows.front(), "nu")) + "): no transition at or below it";
  else
    out.note = column + " stayed >= " + g(threshold) + " down to the loosest state (nu = " +
               g(number(rows.back(), "nu")) + ", " + g(loosest) + "): the transition lies below it";
  return out;
}

JammingTransitions jamming_transitions(const std::vector<json>& rows, double threshold_a, double threshold_b) {
  JammingTransitions t;
  t.states = rows.size();
  t.first = threshold_crossing(rows, "network_fraction_A", threshold_a);
  t.second = threshold_crossing(rows, "network_fraction_B", threshold_b);
  t.small_jammed_fraction = kNaN;
  double loosest = INFINITY;
  for (const auto& r : rows)
    if (number(r, "network_fraction_A") >= threshold_a && number(r, "nu") < loosest) {
      loosest = number(r, "nu");
      t.small_jammed_fraction = number(r, "network_fraction_B");
    }
  return t;
}

json transitions_json(const std::vector<json>& rows, double threshold_a, double threshold_b) {
  // one run: its sweep point (when the table is a sweep's over other keys), mixture and seed
  using Key = std::tuple<double, double, double, double>;
  std::map<Key, std::vector<json>> runs;
  for (const auto& r : rows) {
    auto k = [&](const char* c) { return has_number(r, c) ? r[c].get<double>() : -1.0; };
    runs[{k("sweep_point"), k("N_A_total"), k("N_B_total"), k("seed")}].push_back(r);
  }
  json out = json::array();
  for (const auto& [key, rs] : runs) {
    const JammingTransitions t = jamming_transitions(rs, threshold_a, threshold_b);
    const json& r0 = rs.front();
    json j;
    if (std::get<0>(key) >= 0) j["sweep_point"] = std::get<0>(key);
    j["N_A_total"] = num(number(r0, "N_A_total"));
    j["N_B_total"] = num(number(r0, "N_B_total"));
    j["seed"] = num(number(r0, "seed"));
    j["size_ratio"] = num(number(r0, "size_ratio"));
    j["x_s"] = num(number(r0, "x_s"));
    j["states"] = t.states;
    j["phi_j1"] = num(t.first.nu);
    j["phi_j1_star"] = num(t.first.nu_star);
    j["phi_j2"] = num(t.second.nu);
    j["phi_j2_star"] = num(t.second.nu_star);
    j["small_jammed_fraction"] = num(t.small_jammed_fraction);
    j["nu_c"] = num(number(r0, "nu_c"));
    if (!t.first.note.empty()) j["phi_j1_note"] = t.first.note;
    if (!t.second.note.empty()) j["phi_j2_note"] = t.second.note;
    out.push_back(j);
  }
  return json{{"threshold_a", threshold_a}, {"threshold_b", threshold_b}, {"runs", out}};
}

}  // namespace granmix
