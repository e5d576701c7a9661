// The equilibrium certificate as the runner sees it: a hook that certifies one relaxed state
// and may return its Newton-polished positions. The runner (granmix/run.hpp, RunOptions::
// certify) calls it; the KINSOL certificate (granmix/kinsol_certificate.hpp, kinsol_certifier)
// provides it, so that granmix_core stays free of SUNDIALS.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "granmix/snapshot.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

/// What an equilibrium certificate tells the runner about one relaxed state.
struct CertifyResult {
  /// Scalars for the row, keys eq_*; must contain eq_passes, eq_converged, eq_contacts_opened
  /// and eq_contacts_closed (1/0 and counts).
  std::map<std::string, double> columns;
  /// The Newton-polished positions (snapshot order), when asked for and the solve converged.
  std::vector<Vec3> polished;
  /// The state failed on a check that a tighter relaxation can cure (the input residual or the
  /// Newton correction); the runner then relaxes it further (RunOptions::relax_further).
  bool relax_further = false;
};

/// Equilibrium certificate of a relaxed state, called as certify(state, want_polished).
using Certifier = std::function<CertifyResult(const Snapshot&, bool)>;

}  // namespace granmix
