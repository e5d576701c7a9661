// A frictional state in a snapshot (docs/format.md: /granmix/rotation, /granmix/contacts and
// the friction attributes): written and read back exactly, so that a run resumed from the file
// continues bit for bit as one restarted from the state in memory; frictionless files keep
// their layout and read as before.
#include <gtest/gtest.h>
#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>
#endif

#include "granmix/integrator.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"
#include "support/temp_dir.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

Snapshot frictional_gas() {
  PackingSpec spec;
  spec.n_a = 60;
  spec.n_b = 60;
  spec.size_ratio = 0.5;
  spec.nu = 0.40;
  spec.seed = 4;
  Snapshot s = random_gas(spec);
  random_velocities(s, 300.0, 5);  // fast: many collisions at once (the linear law does not care)
  s.material = paper_material();
  s.material.friction = 0.2;
  s.material.tangential_stiffness = 0.3;
  s.material.tangential_viscosity = 0.05;
  return s;
}

void advance(System& sys, int steps) {
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  for (int k = 0; k < steps; ++k) vv.step(sys, dt);
}

// bit for bit (Vec3 has no ==)
bool same(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
bool same(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!same(a[i], b[i])) return false;
  return true;
}
bool same(const std::vector<ContactRecord>& a, const std::vector<ContactRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].i != b[k].i || a[k].j != b[k].j || !same(a[k].xi, b[k].xi)) return false;
  return true;
}

bool has_link(const std::string& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const bool yes = H5Lexists(f, "/granmix", H5P_DEFAULT) > 0 && H5Lexists(f, name, H5P_DEFAULT) > 0;
  H5Fclose(f);
  return yes;
}

}  // namespace

TEST(FrictionSnapshot, RoundTripIsExactAndAResumedRunContinuesBitForBit) {
  TestDir dir;
  System sys(frictional_gas());
  advance(sys, 600);
  const Snapshot mid = sys.snapshot();
  ASSERT_GT(mid.contacts.size(), 5u);
  const std::string path = (dir.path / "mid.h5").string();
  write_snapshot(path, mid);
  const Snapshot back = read_snapshot(path);
  EXPECT_EQ(back.material, mid.material);
  EXPECT_TRUE(same(back.angular_velocity, mid.angular_velocity));
  EXPECT_TRUE(same(back.contacts, mid.contacts));
  for (std::size_t k = 1; k < back.contacts.size(); ++k) {  // sorted by (i, j), i < j
    EXPECT_LT(back.contacts[k - 1].i * 100000 + back.contacts[k - 1].j, back.contacts[k].i * 100000 + back.contacts[k].j);
    EXPECT_LT(back.contacts[k].i, back.contacts[k].j);
  }
  // resumed from the file and restarted from memory: the same trajectory, bit for bit
  System from_file(back), from_memory(mid);
  advance(from_file, 800);
  advance(from_memory, 800);
  const Snapshot a = from_file.snapshot(), b = from_memory.snapshot();
  EXPECT_TRUE(same(a.position, b.position));
  EXPECT_TRUE(same(a.velocity, b.velocity));
  EXPECT_TRUE(same(a.angular_velocity, b.angular_velocity));
  EXPECT_TRUE(same(a.contacts, b.contacts));
  // and the springs matter: the same state without them goes elsewhere
  Snapshot bare = mid;
  bare.contacts.clear();
  System no_springs(bare);
  advance(no_springs, 800);
  EXPECT_FALSE(same(no_springs.snapshot().velocity, a.velocity));
  // the resumed run stays with the uninterrupted one (storage order differs: round-off only)
  advance(sys, 800);
  const Snapshot c = sys.snapshot();
  double worst = 0;
  for (std::size_t i = 0; i < c.size(); ++i) worst = std::max(worst, norm(c.velocity[i] - a.velocity[i]) / 300.0);
  EXPECT_LT(worst, 1e-9);
}

TEST(FrictionSnapshot, FrictionlessFilesHaveNoRotationDatasetsAndReadAsBefore) {
  TestDir dir;
  Snapshot s = frictional_gas();
  s.material.friction = 0;
  System sys(s);
  advance(sys, 10);
  const std::string path = (dir.path / "plain.h5").string();
  write_snapshot(path, sys.snapshot());
  EXPECT_FALSE(has_link(path, "/granmix/rotation"));
  EXPECT_FALSE(has_link(path, "/granmix/contacts"));
  const Snapshot back = read_snapshot(path);
  EXPECT_EQ(back.material.friction, 0.0);
  EXPECT_EQ(back.material.tangential_stiffness, 2.0 / 7.0);
  EXPECT_TRUE(back.angular_velocity.empty());
  EXPECT_TRUE(back.contacts.empty());
  // the committed old snapshots (tests/io/data) still read: frictionless
  for (const auto& e : std::filesystem::directory_iterator(std::string(GRANMIX_SOURCE_DIR) + "/tests/io/data")) {
    if (e.path().extension() != ".h5") continue;
    try {
      const Snapshot old = read_snapshot(e.path().string());
      EXPECT_FALSE(old.material.frictional()) << e.path();
      EXPECT_TRUE(old.contacts.empty()) << e.path();
    } catch (const std::exception&) {
      // the corrupt-file corpus is refused as before (test_snapshot_corrupt.cpp)
    }
  }
}

TEST(FrictionSnapshot, SpringsOfAFrictionlessMaterialOrBadPairsAreRefused) {
  Snapshot s = frictional_gas();
  s.contacts = {ContactRecord{3, 2, Vec3{1e-6, 0, 0}}};
  EXPECT_THROW(s.validate(), std::invalid_argument);
  s.contacts = {ContactRecord{2, 3, Vec3{1e-6, 0, 0}}, ContactRecord{2, 3, Vec3{1e-6, 0, 0}}};
  EXPECT_THROW(System{s}, std::invalid_argument);
  s.contacts = {ContactRecord{2, 3, Vec3{1e-6, 0, 0}}};
  s.material.friction = 0;
  EXPECT_THROW(System{s}, std::invalid_argument);
}
