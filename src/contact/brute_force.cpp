// O(N^2) reference detector: checks every pair under the minimum-image convention.
#include <algorithm>

#include "granmix/detector.hpp"

namespace granmix {
namespace {

class BruteForce final : public Detector {
 public:
  std::string name() const override { return "brute"; }
  void find_pairs(const Box& box, std::span<const Vec3> x, std::span<const double> r, double skin,
                  std::vector<Pair>& out) override {
    out.clear();
    const std::size_t n = x.size();
    if (n == 0) return;
    check_minimum_image(box, *std::max_element(r.begin(), r.end()), skin);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        const double cut = r[i] + r[j] + skin;
        if (norm2(box.minimum_image(x[i] - x[j])) < cut * cut)
          out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
      }
  }
};

}  // namespace

std::unique_ptr<Detector> make_brute_force_detector() { return std::make_unique<BruteForce>(); }

}  // namespace granmix
