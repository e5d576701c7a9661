// The per-contact tangential springs, carried across list changes by particle ids
// (include/granmix/contact_history.hpp).
#include "granmix/contact_history.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace granmix {
namespace {

// ids are below 2^32 (config.hpp kMaxParticles = 1e9): one 64-bit key per unordered pair
std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  const auto lo = std::uint64_t(std::min(a, b)), hi = std::uint64_t(std::max(a, b));
  return (lo << 32) | hi;
}

bool nonzero(const Vec3& v) { return v.x != 0 || v.y != 0 || v.z != 0; }

}  // namespace

void ContactHistory::align(const NeighborList& nl, const Particles& p) {
  if (!have_pending_ && nl.rebuilds() == rebuilds_ && nl.near_rebuilds() == near_rebuilds_) return;
  // the springs by id pair, in the smaller-id-first orientation
  std::unordered_map<std::uint64_t, Vec3> old;
  if (have_pending_) {
    old.reserve(pending_.size());
    for (const ContactRecord& r : pending_) old.emplace(pair_key(r.i, r.j), r.xi);
    pending_.clear();
    have_pending_ = false;
  } else {
    for (std::size_t k = 0; k < xi_.size(); ++k)
      if (nonzero(xi_[k])) old.emplace(key_[k], flip_[k] ? -xi_[k] : xi_[k]);
  }
  const auto& pairs = nl.near().pairs;
  const std::size_t np = pairs.size();
  xi_.assign(np, Vec3{});
  key_.resize(np);
  flip_.resize(np);
  const std::int64_t* id = p.id.data();
  for (std::size_t k = 0; k < np; ++k) {
    const std::int64_t a = id[pairs[k].i], b = id[pairs[k].j];
    key_[k] = pair_key(a, b);
    flip_[k] = a > b;
    if (old.empty()) continue;
    const auto it = old.find(key_[k]);
    if (it != old.end()) xi_[k] = flip_[k] ? -it->second : it->second;
  }
  rebuilds_ = nl.rebuilds();
  near_rebuilds_ = nl.near_rebuilds();
}

std::vector<ContactRecord> ContactHistory::records() const {
  std::vector<ContactRecord> out;
  if (have_pending_) return pending_;
  for (std::size_t k = 0; k < xi_.size(); ++k)
    if (nonzero(xi_[k]))
      out.push_back({std::int64_t(key_[k] >> 32), std::int64_t(key_[k] & 0xffffffffu), flip_[k] ? -xi_[k] : xi_[k]});
  std::sort(out.begin(), out.end(), [](const ContactRecord& a, const ContactRecord& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return out;
}

void ContactHistory::set_records(const std::vector<ContactRecord>& r) {
  std::vector<std::uint64_t> keys;
  keys.reserve(r.size());
  for (const ContactRecord& c : r) {
    if (!(c.i >= 0 && c.i < c.j && c.j < (std::int64_t(1) << 32)))
      throw std::invalid_argument("contact history: pair (" + std::to_string(c.i) + ", " + std::to_string(c.j) +
                                  ") is not two ids with i < j");
    keys.push_back(pair_key(c.i, c.j));
  }
  std::sort(keys.begin(), keys.end());
  if (std::adjacent_find(keys.begin(), keys.end()) != keys.end())
    throw std::invalid_argument("contact history: a pair is listed twice");
  pending_ = r;
  have_pending_ = true;
}

std::size_t ContactHistory::active() const {
  if (have_pending_) return pending_.size();
  return std::size_t(std::count_if(xi_.begin(), xi_.end(), nonzero));
}

}  // namespace granmix
