// The Tsuji dashpot's alpha from the restitution coefficient (granmix/laws/hertz.hpp).
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

#include "granmix/laws/hertz.hpp"
#include "granmix/number_text.hpp"

namespace granmix {

HertzCollision hertz_collision(double alpha) {
  // x'' = -x^{3/2} - alpha x^{1/4} x' from x = 0, x' = 1 until x returns to 0. RK4, with a
  // finer step at the start where x^{1/4} is not smooth; the end by linear interpolation.
  auto acc = [alpha](double x, double v) {
    const double xp = x > 0 ? x : 0.0;
    const double s = std::sqrt(xp);
    return -xp * s - alpha * std::sqrt(s) * v;
  };
  double x = 0, v = 1, t = 0, xmax = 0;
  for (long step = 0; step < 100000000; ++step) {
    const double h = t < 0.01 ? 1e-6 : 1e-4;
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn <= 0 && t > 0) {
      const double s = x / (x - xn);  // fraction of the step at which x = 0
      return {t + s * h, -(v + s * (vn - v)), xmax};
    }
    x = xn;
    v = vn;
    t += h;
    xmax = std::max(xmax, x);
    if (v < 0 && v > -1e-12 && x > 0 && alpha > 0 && step > 1000000) break;  // overdamped: never returns
  }
  return {INFINITY, 0.0, xmax};
}

double hertz_alpha(double e) {
  if (!(e > 0 && e <= 1)) throw std::invalid_argument("material.hertz_restitution = " + gtext(e) + ": must be in (0, 1]");
  if (e == 1) return 0.0;
  static std::mutex mu;
  static std::map<double, double> memo;
  {
    std::lock_guard<std::mutex> lock(mu);
    if (auto it = memo.find(e); it != memo.end()) return it->second;
  }
  // e(alpha) falls monotonically from 1; bracket, then bisect
  double lo = 0, hi = 0.1;
  while (hertz_collision(hi).e > e) {
    lo = hi;
    hi *= 2;
    if (hi > 100) throw std::invalid_argument("material.hertz_restitution = " + gtext(e) + ": too small for the Hertz-Tsuji dashpot");
  }
  for (int it = 0; it < 60 && hi - lo > 1e-10 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (hertz_collision(mid).e > e ? lo : hi) = mid;
  }
  const double alpha = 0.5 * (lo + hi);
  std::lock_guard<std::mutex> lock(mu);
  memo[e] = alpha;
  return alpha;
}

}  // namespace granmix
