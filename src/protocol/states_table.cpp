// The states table: the rows of one relaxed state each, states.csv written and read back.
#include "states_table.hpp"

#include <fstream>
#include <set>
#include <sstream>

#include "granmix/atomic_file.hpp"
#include "granmix/run.hpp"
#include "run_dir.hpp"

using nlohmann::json;

namespace granmix {

json flatten(const json& j, const std::string& prefix) {
  json out = json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "_" + it.key();
    if (it->is_object()) {
      const json sub = flatten(*it, key);
      for (auto& [k2, v2] : sub.items()) out[k2] = v2;
    } else if (it->is_array()) {
      continue;  // tensors and per-particle arrays stay in the snapshot/JSON, not the table
    } else {
      out[key] = *it;
    }
  }
  return out;
}

const std::vector<std::string>& state_columns() {
  static const std::vector<std::string> c{"N_B_total", "beta", "size_ratio", "nu", "seed", "C_star", "nu_star",
                                          "Fv", "p_n", "p", "K", "K_AA", "K_AB", "K_BB", "nu_c",
                                          "K_method"};
  return c;
}

std::string state_row_problem(const json& row, double nu, const MixtureConfig& M) {
  if (!row.is_object()) return "not a JSON object";
  for (const char* k : {"nu", "nu_nominal", "N_A_total", "N_B_total", "seed", "C_star", "p", "p_n"})
    if (!is_number(row, k)) return std::string("key ") + k + " is missing or not a number";
  for (const char* k : {"K", "nu_c"})
    if (!is_number_or_null(row, k)) return std::string("key ") + k + " is missing or not a number";
  if (!row.contains("K_method") || !row["K_method"].is_string()) return "key K_method is missing or not a string";
  if (nu_tag(row["nu_nominal"].get<double>()) != nu_tag(nu))
    return "nu_nominal = " + row["nu_nominal"].dump() + " is not the state of its file name (nu = " + nu_tag(nu) + ")";
  if (row["N_A_total"].get<double>() != double(M.n_a) || row["N_B_total"].get<double>() != double(M.n_b))
    return "N_A_total, N_B_total = " + row["N_A_total"].dump() + ", " + row["N_B_total"].dump() +
           " are not this mixture's " + std::to_string(M.n_a) + ", " + std::to_string(M.n_b);
  if (!row["seed"].is_number_integer() || row["seed"].get<std::uint64_t>() != M.seed)
    return "seed = " + row["seed"].dump() + " is not this mixture's " + std::to_string(M.seed);
  return "";
}

void write_rows_csv(const std::string& path, const std::vector<json>& rows, const std::vector<std::string>& first) {
  std::vector<std::string> cols = first;
  std::set<std::string> have(first.begin(), first.end());
  std::set<std::string> rest;
  for (const auto& r : rows)
    for (auto& [k, v] : r.items())
      if (!have.count(k) && !v.is_object() && !v.is_array()) rest.insert(k);
  cols.insert(cols.end(), rest.begin(), rest.end());
  std::ostringstream o;
  o.precision(12);
  for (std::size_t c = 0; c < cols.size(); ++c) o << (c ? "," : "") << cols[c];
  o << '\n';
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) o << ',';
      auto it = r.find(cols[c]);
      if (it == r.end() || it->is_null()) continue;
      if (it->is_number()) o << it->get<double>();
      else if (it->is_boolean()) o << (it->get<bool>() ? 1 : 0);
      else if (it->is_string()) {
        std::string s = it->get<std::string>();
        for (auto& ch : s) if (ch == ',' || ch == '\n') ch = ';';
        o << s;
      }
    }
    o << '\n';
  }
  write_file_atomically(path, o.str());
}

std::vector<json> read_rows_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  std::vector<json> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    json r = json::object();
    std::size_t c = 0, pos = 0;
    while (c < cols.size()) {
      const std::size_t e = line.find(',', pos);
      const std::string v = line.substr(pos, e == std::string::npos ? std::string::npos : e - pos);
      if (!v.empty()) {
        char* end = nullptr;
        const double d = std::strtod(v.c_str(), &end);
        if (end && *end == '\0') r[cols[c]] = d;
        else r[cols[c]] = v;
      }
      ++c;
      if (e == std::string::npos) break;
      pos = e + 1;
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace granmix
