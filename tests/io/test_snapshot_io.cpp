#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>

#include "granmix/snapshot.hpp"

using namespace granmix;

namespace {
Snapshot small() {
  Snapshot s;
  s.box = Box({1e-2, 2e-2, 3e-2});
  s.position = {{1e-3, 2e-3, 3e-3}, {5e-3, 6e-3, 7e-3}};
  s.radius = {1e-3, 5e-4};
  s.species = {0, 1};
  s.velocity = {{1, 2, 3}, {-1, -2, -3}};
  s.time = 1.5;
  s.step = 42;
  s.stage = "test";
  return s;
}
std::string tmpfile(const std::string& name) { return (std::filesystem::temp_directory_path() / name).string(); }
}  // namespace

TEST(SnapshotIO, RoundTrip) {
  const auto p = tmpfile("granmix_rt.h5");
  write_snapshot(p, small());
  const Snapshot r = read_snapshot(p);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.position[1].y, 6e-3);
  EXPECT_EQ(r.radius[1], 5e-4);
  EXPECT_EQ(r.species[1], 1);
  EXPECT_EQ(r.velocity[0].z, 3);
  EXPECT_EQ(r.box.lengths().z, 3e-2);
  EXPECT_EQ(r.step, 42);
  EXPECT_EQ(r.stage, "test");
  EXPECT_DOUBLE_EQ(r.material.stiffness, 5e8);
}

TEST(SnapshotIO, RefusesBadDataAndWritesNothing) {
  const auto p = tmpfile("granmix_bad.h5");
  std::filesystem::remove(p);
  Snapshot s = small();
  s.radius[1] = 0.0;
  EXPECT_THROW(write_snapshot(p, s), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(p));
  s = small();
  s.position[0].x = NAN;
  EXPECT_THROW(write_snapshot(p, s), std::invalid_argument);
  s = small();
  s.species.pop_back();
  EXPECT_THROW(write_snapshot(p, s), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(p));
}

TEST(SnapshotIO, MissingFile) { EXPECT_THROW(read_snapshot("/nonexistent/x.h5"), std::runtime_error); }
