// The certify/polish policy of a run: the KINSOL certificate of each relaxed state (plugged in
// as RunOptions::certify), acceptance of its Newton polish, and further relaxation of a
// state that fails.
#include "certify_policy.hpp"

#include <cmath>
#include <cstdio>

#include "granmix/fire.hpp"

using nlohmann::json;

namespace granmix {
namespace {

/// Certificate of the relaxed state `s`; with accept_polished, `s` becomes the Newton-polished
/// state when the solve converged without a contact change between non-rattlers, and the
/// eq_* columns are those of the state kept (the polish of the relaxed one: polish_*).
/// Returns whether the certificate asks for a further relaxation; `last` = no further one
/// follows (only then a failure is warned about as final).
bool certify_state(const RunConfig& cfg, const RunOptions::Certifier& certify, Snapshot& s, json& row,
                   const std::string& tag, bool last) {
  const bool accept = cfg.protocol.accept_polished;
  CertifyResult c = certify(s, accept);
  if (accept) {
    auto col = [&](const char* k) { auto it = c.columns.find(k); return it == c.columns.end() ? NAN : it->second; };
    std::string why;
    if (col("eq_converged") != 1.0) why = "the Newton solve did not converge";
    else if (col("eq_contacts_opened") != 0.0 || col("eq_contacts_closed") != 0.0)
      why = "contacts between non-rattlers opened or closed";
    else if (c.polished.size() != s.size()) why = "no polished positions";
    for (const auto& [k, v] : c.columns) row["polish_" + k.substr(3)] = v;  // eq_x -> polish_x
    row["polish_accepted"] = why.empty();
    if (!why.empty()) {
      row["polish_reason"] = why;
      std::fprintf(stderr, "granmix: warning: state %s keeps its relaxed positions: %s\n", tag.c_str(), why.c_str());
    } else {
      s.position = std::move(c.polished);
      s.velocity.assign(s.size(), Vec3{});
      c = certify(s, false);  // the certificate of the state that is kept
    }
  }
  for (const auto& [k, v] : c.columns) row[k] = v;
  const bool failed = row.value("eq_passes", 0.0) != 1.0;
  if (failed && (last || !c.relax_further))
    std::fprintf(stderr, "granmix: warning: state %s failed its equilibrium certificate (see eq_* columns)\n",
                 tag.c_str());
  return failed && c.relax_further;
}

}  // namespace

json certify_relaxed(const Stages& st, const RunOptions::Certifier& certify, System& sys, Driver& d,
                     Snapshot& relaxed, const std::string& tag, int relax_further) {
  // A state that fails on the residual or the correction is relaxed further by FIRE with a
  // 10x tighter force tolerance each time and certified again (relaxed further or reported as
  // failed); the row keeps the last certificate and a warning if it still fails.
  json checks = json::object();
  int attempts = 1;
  std::int64_t further_steps = 0;
  double tol = st.cfg.protocol.relax_force_tol;
  for (;; ++attempts) {
    checks = json::object();
    const bool last = attempts > relax_further;
    if (!certify_state(st.cfg, certify, relaxed, checks, tag, last) || last) break;
    tol /= 10;
    const FireResult fr = fire_relax(sys, st.fire_options(d, tol));
    further_steps += fr.steps;
    std::fprintf(stderr,
                 "granmix: state %s failed its equilibrium certificate; relaxed further by FIRE to %.0e "
                 "(%lld steps, residual %.2e), certifying again\n",
                 tag.c_str(), tol, static_cast<long long>(fr.steps), fr.residual);
    relaxed = sys.snapshot();
  }
  checks["eq_attempts"] = attempts;
  checks["eq_further_steps"] = further_steps;
  return checks;
}

}  // namespace granmix
