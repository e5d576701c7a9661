// The H5MD trajectory (include/granmix/trajectory.hpp): frames append, each frame reads back
// as written, a resumed run's first frame drops the frames an earlier attempt recorded after
// the state it resumed from (no duplicates), another particle set is refused, a damaged file is
// moved aside, and the XDMF files list one grid per frame.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/temp_dir.hpp"
#include "granmix/trajectory.hpp"
#include "granmix/xdmf.hpp"

using namespace granmix;
namespace fs = std::filesystem;
using TempDir = granmix::testing::TestDir;

namespace {

Snapshot frame(double t, double scale) {
  Snapshot s;
  s.box = Box({1e-2 * scale, 1e-2 * scale, 1e-2 * scale});
  s.position = {{1e-3 * scale, 2e-3, 3e-3}, {5e-3, 6e-3 * scale, 7e-3}};
  s.radius = {1e-3, 5e-4};
  s.species = {0, 1};
  s.velocity = {{t, 0, 0}, {0, -t, 0}};
  s.time = t;
  s.step = static_cast<std::int64_t>(t * 1000);
  return s;
}

std::vector<double> read_doubles(const std::string& path, const char* name) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  std::vector<double> v(H5Sget_simple_extent_npoints(sp));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(Trajectory, FramesAppendAndReadBack) {
  TempDir d;
  const std::string p = d.file("trajectory.h5");
  TrajectoryWriter w(p);
  EXPECT_TRUE(w.frame_times().empty());
  EXPECT_FALSE(fs::exists(p));  // nothing before the first frame
  w.append(frame(0.0, 1.0));
  w.append(frame(0.5, 0.9));
  w.append(frame(1.0, 0.8));
  EXPECT_EQ(w.frame_times(), (std::vector<double>{0.0, 0.5, 1.0}));
  const auto pos = read_doubles(p, "/particles/trajectory/position/value");
  ASSERT_EQ(pos.size(), 3u * 2 * 3);
  EXPECT_DOUBLE_EQ(pos[6 * 1 + 0], 1e-3 * 0.9);  // frame 1, particle 0, x
  EXPECT_DOUBLE_EQ(pos[6 * 2 + 4], 6e-3 * 0.8);  // frame 2, particle 1, y
  const auto vel = read_doubles(p, "/particles/trajectory/velocity/value");
  EXPECT_DOUBLE_EQ(vel[6 * 2 + 0], 1.0);
  EXPECT_DOUBLE_EQ(vel[6 * 1 + 4], -0.5);
  const auto edges = read_doubles(p, "/particles/trajectory/box/edges/value");
  ASSERT_EQ(edges.size(), 27u);
  EXPECT_DOUBLE_EQ(edges[9 * 2 + 4], 0.8e-2);
  EXPECT_DOUBLE_EQ(edges[9 * 2 + 1], 0.0);
  EXPECT_EQ(read_doubles(p, "/particles/trajectory/position/step"), (std::vector<double>{0, 500, 1000}));
  EXPECT_EQ(read_doubles(p, "/particles/trajectory/radius"), (std::vector<double>{1e-3, 5e-4}));
  // the XDMF: one particle grid per frame, the box in its own file, one hexahedron per frame
  const std::string x = slurp(d.path / "trajectory.xdmf");
  EXPECT_EQ(count(x, "<Grid Name=\"frame "), 3u);
  EXPECT_EQ(count(x, "Hexahedron"), 0u);
  // frame 2 of the (3, 2, 3) datasets by XDMF 3's dataspace selection start:stride:count:dataspace
  EXPECT_NE(x.find("<DataItem Dimensions=\"2 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
                   "trajectory.h5:/particles/trajectory/position/value|2 0 0:1 1 1:1 2 3:3 2 3</DataItem>"),
            std::string::npos);
  EXPECT_EQ(count(x, "|2 0 0:1 1 1:1 2 3:3 2 3</DataItem>"), 2u);  // position and velocity
  EXPECT_EQ(count(x, "HyperSlab"), 0u);
  const std::string b = slurp(d.path / "trajectory_box.xdmf");
  EXPECT_EQ(count(b, "Hexahedron"), 3u);
}

TEST(Trajectory, ResumeDropsTheFramesAfterTheRestart) {
  TempDir d;
  const std::string p = d.file("trajectory.h5");
  {
    TrajectoryWriter w(p);
    for (double t : {0.0, 0.5, 1.0, 1.5}) w.append(frame(t, 1.0 - t / 10));
  }
  // a new process resumes from the state at t = 0.7: its first frame (t = 1.0) replaces the
  // frames at 1.0 and 1.5 of the interrupted attempt
  TrajectoryWriter w(p);
  w.append(frame(1.0, 0.5));
  EXPECT_EQ(w.frame_times(), (std::vector<double>{0.0, 0.5, 1.0}));
  const auto pos = read_doubles(p, "/particles/trajectory/position/value");
  ASSERT_EQ(pos.size(), 18u);
  EXPECT_DOUBLE_EQ(pos[12], 1e-3 * 0.5);  // the new frame, not the old one
  w.append(frame(1.5, 0.4));
  EXPECT_EQ(w.frame_times(), (std::vector<double>{0.0, 0.5, 1.0, 1.5}));
  EXPECT_EQ(count(slurp(d.path / "trajectory.xdmf"), "<Grid Name=\"frame "), 4u);
}

TEST(Trajectory, OtherParticlesAreRefusedAndADamagedFileMovedAside) {
  TempDir d;
  const std::string p = d.file("trajectory.h5");
  TrajectoryWriter w(p);
  w.append(frame(0.0, 1.0));
  Snapshot three = frame(1.0, 1.0);
  three.position.push_back({1e-3, 1e-3, 1e-3});
  three.radius.push_back(1e-3);
  three.species.push_back(0);
  three.velocity.push_back({});
  try {
    w.append(three);
    FAIL() << "a state of 3 particles was appended to a trajectory of 2";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("holds 2 particles"), std::string::npos) << e.what();
  }
  EXPECT_EQ(w.frame_times().size(), 1u);
  { std::ofstream(p, std::ios::trunc) << "not hdf5"; }
  w.append(frame(2.0, 1.0));
  EXPECT_TRUE(fs::exists(p + ".damaged"));
  EXPECT_EQ(w.frame_times(), (std::vector<double>{2.0}));
}
