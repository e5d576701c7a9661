// The frictional force loop (friction_loop.hpp).
#include "core/friction_loop.hpp"

#include <algorithm>
#include <cmath>

#include "core/pair_loop.hpp"

namespace granmix::detail {
namespace {

// The loop, compiled per case: kDashpot (gamma_t > 0: the tangential velocity at the dashpot's
// velocities is needed), kAdvance (dt > 0: the springs advance by the motion of the step), and
// kRows: row by row with the owner's force and torque in registers (dense packings), else pair
// by pair, chosen as the frictionless loop chooses (pair_loop.hpp, row_traversal).
template <bool kForces, bool kStats, bool kDashpot, bool kAdvance, bool kRows>
ForceStats loop(const NeighborList& nl, const Particles& p, const FrictionInputs& in, const Box& box,
                const LinearSpringDashpot& law, const CoulombTangential& tl, Vec3* __restrict xi,
                Vec3* __restrict f, Vec3* __restrict tq) {
  ForceStats st;
  double maxov = 0.0;
  Vec3 shift[27];
  for (int c = 0; c < 27; ++c) shift[c] = NeighborList::image_shift(c, box.lengths());
  const Vec3 rate = box.strain_rate();
  const Vec3* __restrict x = p.position.data();
  const double* __restrict r = p.radius.data();
  const std::int32_t* __restrict sp = p.species.data();
  const Vec3 *__restrict v = in.v, *__restrict w = in.w, *__restrict vs = in.v_step, *__restrict ws = in.w_step;
  const double dt = in.dt;
  const double kt = tl.kt, gt = tl.gamma_t, mu = tl.mu, inv_kt = 1.0 / tl.kt;
  const NeighborList::View list = nl.near();
  const Pair* __restrict pairs = list.pairs.data();
  const std::uint8_t* __restrict img = list.images.data();

  // one pair of owner i (its data xi_, vi, ...): adds to fi, ti (the owner's) and to f[j], tq[j]
  auto pair = [&](std::size_t k, std::uint32_t i, std::uint32_t j, const Vec3& xpos, const Vec3& vi, const Vec3& wi,
                  const Vec3& vsi, const Vec3& wsi, double ri, Vec3& fi, Vec3& ti) {
    const Vec3 d = xpos - x[j] + shift[img[k]];
    const double rj = r[j], cut = ri + rj;
    const double r2 = norm2(d);
    if (r2 >= cut * cut) {
      if constexpr (kForces) xi[k] = Vec3{};  // the contact ended: its spring goes
      return;
    }
    const double dist = std::sqrt(r2), inv = 1.0 / dist, delta = cut - dist;
    const Vec3 aff = cmul(rate, d);  // relative velocity of the affine field
    const Vec3 vrel = vi - v[j] + aff;
    const double vd = dot(vrel, d);
    const double fn = law.normal_force(delta, vd, inv, PairData{});
    const Vec3 n = inv * d;
    // lever arms to the contact point, a_i + a_j = |d| (laws/tangential.hpp)
    const double ai = ri - 0.5 * delta, aj = rj - 0.5 * delta;
    // the spring rotated into the tangent plane, advanced by the tangential motion of the
    // contact point over the step: u = v_i - v_j - (a_i w_i + a_j w_j) x n (the cross product
    // is tangential already)
    Vec3 s = xi[k];
    s -= dot(n, s) * n;
    if constexpr (kAdvance) {
      const Vec3 vsr = vsi - vs[j] + aff;
      const Vec3 us = vsr - dot(vsr, n) * n - cross(ai * wsi + aj * ws[j], n);
      s += dt * us;
    }
    Vec3 ft = -kt * s;
    Vec3 u{};
    if constexpr (kDashpot) {
      u = vrel - (vd * inv) * n - cross(ai * wi + aj * w[j], n);
      ft -= gt * u;
    }
    const double lim = fn > 0 ? mu * fn : 0.0;
    const double f2 = norm2(ft);
    const bool sliding = f2 > lim * lim;
    if (sliding) {
      ft = f2 > 0 ? (lim / std::sqrt(f2)) * ft : Vec3{0, 0, 0};
      s = kDashpot ? -inv_kt * (ft + gt * u) : -inv_kt * ft;
    }
    if constexpr (kForces) {
      xi[k] = s;
      const Vec3 F = (fn * inv) * d + ft;
      fi += F;
      f[j] -= F;
      const Vec3 nf = cross(n, ft);
      ti -= ai * nf;
      tq[j] -= aj * nf;
    }
    if constexpr (kStats) {
      ++st.contacts;
      st.sliding += sliding;
      st.potential += law.potential(delta) + tl.potential(s);
      st.virial[contact_type(sp[i], sp[j])] += fn * dist;  // l . f_t = 0: l is along n
      maxov = std::max(maxov, delta / std::min(ri, rj));
    }
  };
  const Vec3 zero{};
  if constexpr (kRows) {
    const std::uint32_t* off = list.offsets.data();
    for (const std::uint32_t i : list.rows) {
      const Vec3 xpos = x[i], vi = v[i], wi = kDashpot ? w[i] : zero;
      const Vec3 vsi = kAdvance ? vs[i] : zero, wsi = kAdvance ? ws[i] : zero;
      const double ri = r[i];
      Vec3 fi{}, ti{};
      for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) pair(k, i, pairs[k].j, xpos, vi, wi, vsi, wsi, ri, fi, ti);
      if constexpr (kForces) {
        f[i] += fi;
        tq[i] += ti;
      }
    }
  } else {
    const std::size_t np = list.pairs.size();
    for (std::size_t k = 0; k < np; ++k) {
      const std::uint32_t i = pairs[k].i;
      Vec3 fi{}, ti{};
      pair(k, i, pairs[k].j, x[i], v[i], kDashpot ? w[i] : zero, kAdvance ? vs[i] : zero, kAdvance ? ws[i] : zero, r[i],
           fi, ti);
      if constexpr (kForces) {
        f[i] += fi;
        tq[i] += ti;
      }
    }
  }
  st.max_overlap_ratio = maxov;
  return st;
}

}  // namespace

template <bool kForces, bool kStats>
ForceStats friction_loop(const NeighborList& nl, const Particles& p, const FrictionInputs& in, const Box& box,
                         const LinearSpringDashpot& law, const CoulombTangential& tl, Vec3* xi, Vec3* f, Vec3* tq) {
  const bool rows = row_traversal(nl.near());
  const bool dashpot = tl.gamma_t != 0, advance = in.dt != 0;
  auto go = [&](auto kd, auto ka) {
    constexpr bool kD = decltype(kd)::value, kA = decltype(ka)::value;
    return rows ? loop<kForces, kStats, kD, kA, true>(nl, p, in, box, law, tl, xi, f, tq)
                : loop<kForces, kStats, kD, kA, false>(nl, p, in, box, law, tl, xi, f, tq);
  };
  using T = std::true_type;
  using F = std::false_type;
  if (dashpot) return advance ? go(T{}, T{}) : go(T{}, F{});
  return advance ? go(F{}, T{}) : go(F{}, F{});
}

template ForceStats friction_loop<true, false>(const NeighborList&, const Particles&, const FrictionInputs&, const Box&,
                                               const LinearSpringDashpot&, const CoulombTangential&, Vec3*, Vec3*, Vec3*);
template ForceStats friction_loop<true, true>(const NeighborList&, const Particles&, const FrictionInputs&, const Box&,
                                              const LinearSpringDashpot&, const CoulombTangential&, Vec3*, Vec3*, Vec3*);
template ForceStats friction_loop<false, true>(const NeighborList&, const Particles&, const FrictionInputs&, const Box&,
                                               const LinearSpringDashpot&, const CoulombTangential&, Vec3*, Vec3*, Vec3*);

}  // namespace granmix::detail
