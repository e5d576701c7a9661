// `granmix pores` end to end (contracts.md): CSV layout, JSON summary, errors leave no file.
// Skipped when the granmix executable has not been built.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"

using namespace granmix;
namespace fs = std::filesystem;

namespace {
struct Result {
  int status;
  std::string out;
};
Result run(const std::string& args) {
  const std::string cmd = std::string(GRANMIX_EXE) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  return {pclose(p), out};
}
nlohmann::json last_json(const std::string& out) {
  std::istringstream in(out);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return nlohmann::json::parse(last);
}
fs::path tmp(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("granmix_pores_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}
/// Simple cubic lattice of touching spheres (radius R), n^3, species A.
Snapshot sc(int n, double R) {
  Snapshot s;
  s.box = Box({2 * R * n, 2 * R * n, 2 * R * n});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        s.position.push_back({2 * R * (i + 0.5), 2 * R * (j + 0.5), 2 * R * (k + 0.5)});
        s.radius.push_back(R);
        s.species.push_back(0);
      }
  return s;
}
}  // namespace

class PoresCli : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(GRANMIX_EXE)) << "granmix not built at " << GRANMIX_EXE;
  }
  void TearDown() override { fs::remove_all(tmp("x").parent_path()); }
};

TEST_F(PoresCli, CsvAndSummaryOfSimpleCubic) {
  const double R = 1e-3;
  const auto snap = tmp("sc.h5"), csv = tmp("sc.csv");
  write_snapshot(snap.string(), sc(4, R));
  const auto r = run("pores " + snap.string() + " --species A --out " + csv.string());
  ASSERT_EQ(r.status, 0);
  const auto js = last_json(r.out);
  EXPECT_EQ(js["bodies"], 64);
  EXPECT_EQ(js["throats"], 192);
  EXPECT_EQ(js["hidden"], 0);
  EXPECT_EQ(js["cells"].get<int>() > 0, true);
  EXPECT_NEAR(js["body_radius"]["q50"].get<double>(), (std::sqrt(3.0) - 1) * R, 1e-9 * R);
  EXPECT_NEAR(js["throat_radius"]["q10"].get<double>(), (std::sqrt(2.0) - 1) * R, 1e-9 * R);
  for (const char* k : {"q10", "q25", "q50", "q75", "q90", "mean"}) EXPECT_TRUE(js["body_radius"].contains(k)) << k;
  EXPECT_EQ(js["body_histogram"]["edges"].size(), 21u);
  EXPECT_EQ(js["body_histogram"]["volume"].size(), 20u);
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "kind,radius,x,y,z");
  int bodies = 0, throats = 0;
  while (std::getline(in, line)) {
    if (line.rfind("body,", 0) == 0) ++bodies;
    else if (line.rfind("throat,", 0) == 0) ++throats;
    else ADD_FAILURE() << line;
  }
  EXPECT_EQ(bodies, 64);
  EXPECT_EQ(throats, 192);
  // Without merging every tetrahedron is a body.
  const auto u = run("pores " + snap.string() + " --no-merge");
  ASSERT_EQ(u.status, 0);
  EXPECT_EQ(last_json(u.out)["bodies"], last_json(u.out)["cells"]);
}

TEST_F(PoresCli, ErrorsWriteNothing) {
  const double R = 1e-3;
  auto s = sc(4, R);
  for (auto& sp : s.species) sp = 1;
  const auto snap = tmp("fines.h5"), csv = tmp("none.csv");
  write_snapshot(snap.string(), s);
  EXPECT_NE(run("pores " + snap.string() + " --species A --out " + csv.string()).status, 0);
  EXPECT_FALSE(fs::exists(csv));
  auto big = sc(4, R);
  big.radius[0] = 2.5 * R;  // >= L/4 = 2 R
  write_snapshot(snap.string(), big);
  EXPECT_NE(run("pores " + snap.string() + " --out " + csv.string()).status, 0);
  EXPECT_FALSE(fs::exists(csv));
  EXPECT_NE(run("pores " + snap.string() + " --species B").status, 0);
}
