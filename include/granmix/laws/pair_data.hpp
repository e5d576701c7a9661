// What a contact law may read of the two particles of a pair, besides the overlap.
#pragma once

namespace granmix {

struct PairData {
  double ri, rj;          ///< radii, m
  double inv_mi, inv_mj;  ///< inverse masses, 1/kg
  double r_eff() const { return ri * rj / (ri + rj); }
  double m_eff() const { return 1.0 / (inv_mi + inv_mj); }
};

inline double effective_radius(double ri, double rj) { return ri * rj / (ri + rj); }

}  // namespace granmix
