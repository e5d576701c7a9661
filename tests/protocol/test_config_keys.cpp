// The table of configuration keys (config_keys()): every key's range fits its field, the
// defaults lie in their ranges, every key is parsed, range-checked and written from the table.
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "granmix/config.hpp"
#include "granmix/detector.hpp"

using namespace granmix;

namespace {

template <class T>
struct element { using type = T; };
template <class T>
struct element<std::vector<T>> { using type = T; };

std::string error_of(const std::string& toml) {
  try {
    parse_config(toml, "k.toml", Check::keys);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string one(const ConfigKey& k, const std::string& value) {
  return "[" + std::string(k.section) + "]\n" + k.name + " = " + value + "\n";
}

bool is_list(const ConfigKey& k) { return k.type == ConfigKey::Type::numbers || k.type == ConfigKey::Type::integers; }

}  // namespace

TEST(ConfigKeys, RangesFitTheirFields) {
  for (const auto& k : config_keys()) {
    if (k.type != ConfigKey::Type::integer && k.type != ConfigKey::Type::integers) continue;
    EXPECT_LE(k.ilo, k.ihi) << k.full_name();
    std::visit(
        [&](auto f) {
          using T = std::decay_t<decltype(f(std::declval<RunConfig&>()))>;
          using E = typename element<T>::type;
          if constexpr (std::is_same_v<E, int>) {
            EXPECT_GE(k.ilo, INT_MIN) << k.full_name();
            EXPECT_LE(k.ihi, INT_MAX) << k.full_name();
          } else if constexpr (std::is_same_v<E, std::uint64_t>) {
            EXPECT_GE(k.ilo, 0) << k.full_name();
          } else {
            ADD_FAILURE() << k.full_name() << ": an integer key on a field of another type";
          }
        },
        k.field);
  }
}

TEST(ConfigKeys, DefaultsLieInTheirRangesAndEveryKeyIsDocumented) {
  const RunConfig d;
  EXPECT_NO_THROW(validate_keys(d));
  EXPECT_NO_THROW(validate_run(d));
  std::set<std::string> names;
  for (const auto& k : config_keys()) {
    EXPECT_TRUE(names.insert(k.full_name()).second) << k.full_name() << " declared twice";
    EXPECT_GT(std::string(k.meaning).size(), 5u) << k.full_name();
    if (k.type == ConfigKey::Type::number || k.type == ConfigKey::Type::numbers) {
      EXPECT_TRUE(std::isfinite(k.lo) && std::isfinite(k.hi) && k.lo < k.hi) << k.full_name();
    }
    if (k.type == ConfigKey::Type::string) EXPECT_FALSE(k.choices.empty()) << k.full_name();
    if (is_list(k)) EXPECT_GT(k.max_entries, 0u) << k.full_name();
  }
  EXPECT_EQ(names.size(), 48u);  // a new key changes this, and docs/user-guide.md's table (config --list --markdown)
}

TEST(ConfigKeys, TheDetectorKeyOffersEveryDetector) {
  bool found = false;
  for (const auto& k : config_keys())
    if (k.full_name() == "protocol.detector") {
      found = true;
      EXPECT_EQ(k.choices, detector_names());
    }
  EXPECT_TRUE(found);
}

TEST(ConfigKeys, EveryNumberRefusesNonFiniteAndOutOfRangeValues) {
  for (const auto& k : config_keys()) {
    if (k.type != ConfigKey::Type::number && k.type != ConfigKey::Type::numbers) continue;
    auto v = [&](const std::string& x) { return is_list(k) ? "[" + x + "]" : x; };
    for (const std::string bad : {"inf", "-inf", "nan", "1e308", "-1e308"}) {
      const std::string e = error_of(one(k, v(bad)));
      EXPECT_NE(e.find(k.full_name()), std::string::npos) << k.full_name() << " = " << bad << ": " << e;
      EXPECT_NE(e.find(k.range_text()), std::string::npos) << e;
    }
    // just outside each end
    const double below = k.lo_open ? k.lo : k.lo == 0 ? -1e-3 : std::nextafter(k.lo, -INFINITY);
    const double above = k.hi_open ? k.hi : std::nextafter(k.hi, INFINITY);
    for (double x : {below, above}) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", x);
      std::string t = buf;
      if (t.find_first_of(".e") == std::string::npos) t += ".0";
      EXPECT_NE(error_of(one(k, v(t))).find(k.full_name()), std::string::npos) << k.full_name() << " = " << t;
    }
  }
}

TEST(ConfigKeys, EveryIntegerIsCheckedIn64Bits) {
  for (const auto& k : config_keys()) {
    if (k.type != ConfigKey::Type::integer && k.type != ConfigKey::Type::integers) continue;
    auto v = [&](const std::string& x) { return is_list(k) ? "[" + x + "]" : x; };
    std::vector<std::string> bad{std::to_string(k.ilo - 1), "1.0", "\"1\""};
    if (k.ihi < INT64_MAX) bad.push_back(std::to_string(k.ihi + 1));
    bad.push_back(std::to_string((std::int64_t(1) << 32) + k.ilo));  // wrapped to ilo in 32 bits
    for (const auto& x : bad) {
      if (x == std::to_string((std::int64_t(1) << 32) + k.ilo) && (std::int64_t(1) << 32) + k.ilo <= k.ihi) continue;
      EXPECT_NE(error_of(one(k, v(x))).find(k.full_name()), std::string::npos) << k.full_name() << " = " << x;
    }
  }
}

TEST(ConfigKeys, TheCanonicalTomlHoldsEveryKeyOnceInTableOrder) {
  const RunConfig d;
  const std::string t = to_toml(d);
  std::size_t at = 0;
  for (const auto& k : config_keys()) {
    if (k.optional) {  // not given by default: not written
      EXPECT_EQ(k.value_text(d), "(not given)") << k.full_name();
      EXPECT_EQ(t.find("\n" + std::string(k.name) + " = "), std::string::npos) << k.full_name() << " in\n" << t;
      continue;
    }
    const std::string line = "\n" + std::string(k.name) + " = " + k.value_text(d) + "\n";
    const auto p = t.find(line, at == 0 ? 0 : at - 1);
    ASSERT_NE(p, std::string::npos) << k.full_name() << " missing or out of order in\n" << t;
    at = p + line.size();
  }
  EXPECT_EQ(to_toml(parse_config(t)), t);
}

TEST(ConfigKeys, DifferingKeysNamesWhatChanged) {
  const RunConfig a = parse_config("[sweep]\nn_b = [50, 400]\n");
  RunConfig b = a;
  EXPECT_TRUE(differing_keys(a, b).empty());
  b.material.stiffness *= 2;
  b.protocol.nu_states = {0.8};
  b.sweep.jobs = 1;
  EXPECT_EQ(differing_keys(a, b), (std::vector<std::string>{"material.stiffness", "protocol.nu_states", "sweep.jobs"}));
  EXPECT_EQ(differing_keys(a, b, false), (std::vector<std::string>{"material.stiffness", "protocol.nu_states"}));
}
