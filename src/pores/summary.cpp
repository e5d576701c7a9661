// Statistics of a pore network: radius quantiles, number- and volume-weighted histograms of
// body radii, and the accessibility of the network to a fine of given radius.
#include <algorithm>
#include <cmath>

#include "granmix/pores.hpp"

namespace granmix {

RadiusStats radius_stats(std::vector<double> r) {
  RadiusStats s;
  s.count = r.size();
  if (r.empty()) return s;
  std::sort(r.begin(), r.end());
  double sum = 0;
  for (double v : r) sum += v;
  s.mean = sum / double(r.size());
  s.min = r.front();
  s.max = r.back();
  // Linear interpolation between order statistics (Hyndman & Fan 1996, definition 7, the
  // default of numpy.quantile and R).
  auto q = [&](double p) {
    const double h = p * double(r.size() - 1);
    const auto lo = std::size_t(std::floor(h));
    const auto hi = std::min(lo + 1, r.size() - 1);
    return r[lo] + (h - double(lo)) * (r[hi] - r[lo]);
  };
  s.q10 = q(0.10);
  s.q25 = q(0.25);
  s.q50 = q(0.50);
  s.q75 = q(0.75);
  s.q90 = q(0.90);
  return s;
}

RadiusHistogram body_histogram(const PoreNetwork& net, int bins) {
  RadiusHistogram h;
  if (bins < 1) bins = 1;
  double r_max = 0;
  for (const auto& b : net.bodies) r_max = std::max(r_max, b.radius);
  if (!(r_max > 0)) r_max = 1;  // all bodies closed: one nominal bin range
  h.edges.resize(std::size_t(bins) + 1);
  for (int k = 0; k <= bins; ++k) h.edges[std::size_t(k)] = r_max * k / bins;
  h.number.assign(std::size_t(bins), 0.0);
  h.volume.assign(std::size_t(bins), 0.0);
  double nt = 0, vt = 0;
  for (const auto& b : net.bodies) {
    auto k = std::size_t(std::floor(b.radius / r_max * bins));
    k = std::min(k, std::size_t(bins - 1));
    const double v = std::max(b.void_volume, 0.0);
    h.number[k] += 1;
    h.volume[k] += v;
    nt += 1;
    vt += v;
  }
  if (nt > 0)
    for (auto& x : h.number) x /= nt;
  if (vt > 0)
    for (auto& x : h.volume) x /= vt;
  return h;
}

FineAccess fine_access(const PoreNetwork& net, double r_fine) {
  FineAccess a;
  double nb = 0, vb = 0, vt = 0;
  for (const auto& b : net.bodies) {
    const double v = std::max(b.void_volume, 0.0);
    vt += v;
    if (b.open && r_fine <= b.radius) nb += 1, vb += v;
  }
  if (!net.bodies.empty()) a.bodies_hosting = nb / double(net.bodies.size());
  if (vt > 0) a.volume_hosting = vb / vt;
  double nt = 0;
  for (const auto& t : net.throats)
    if (t.open && r_fine <= t.radius) nt += 1;
  if (!net.throats.empty()) a.throats_passable = nt / double(net.throats.size());
  return a;
}

}  // namespace granmix
