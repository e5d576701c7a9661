// XDMF next to a snapshot (include/granmix/xdmf.hpp): the file is well-formed XML (checked by a
// small tag-balance parser), has the XDMF 3 root, a Polyvertex topology with N elements, the
// geometry and the attributes referencing the snapshot's datasets with the right dimensions
// and types (connectivity the id dataset, geometry and velocity frame 0 of the H5MD layout), no
// box in it; the box as one hexahedron in a file of its own; both are written atomically next
// to the .h5 and refer to the .h5 by its bare name; a bad snapshot or an unwritable place
// leaves no file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_dir.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/xdmf.hpp"

using namespace granmix;
namespace fs = std::filesystem;

namespace {

Snapshot three(bool with_velocity) {
  Snapshot s;
  s.box = Box({1e-2, 2e-2, 3e-2});
  s.position = {{1e-3, 2e-3, 3e-3}, {5e-3, 6e-3, 7e-3}, {9e-3, 1e-2, 2e-2}};
  s.radius = {1e-3, 5e-4, 5e-4};
  s.species = {0, 1, 1};
  if (with_velocity) s.velocity = {{1, 2, 3}, {-1, -2, -3}, {0, 0, 0}};
  s.time = 2.5;
  s.stage = "relaxed";
  return s;
}

struct Element {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::string text;  // character data directly inside (trimmed)
  std::vector<int> children;
  int parent = -1;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

// Parses the subset of XML the writer produces (declaration, DOCTYPE, elements, attributes in
// double quotes, character data). Fails the test on unbalanced or malformed tags.
std::vector<Element> parse(const std::string& xml) {
  std::vector<Element> els;
  std::vector<int> stack;
  std::size_t i = 0;
  bool root_closed = false;
  while (i < xml.size()) {
    const std::size_t lt = xml.find('<', i);
    const std::string chars = xml.substr(i, (lt == std::string::npos ? xml.size() : lt) - i);
    if (!trim(chars).empty()) {
      EXPECT_FALSE(stack.empty()) << "text outside the root: " << chars;
      if (!stack.empty()) els[stack.back()].text += trim(chars);
    }
    if (lt == std::string::npos) break;
    const std::size_t gt = xml.find('>', lt);
    EXPECT_NE(gt, std::string::npos) << "unterminated tag";
    if (gt == std::string::npos) break;
    std::string tag = xml.substr(lt + 1, gt - lt - 1);
    i = gt + 1;
    if (tag.starts_with("?") || tag.starts_with("!")) continue;  // declaration, DOCTYPE
    if (tag.starts_with("/")) {
      EXPECT_FALSE(stack.empty()) << "closing " << tag << " without opening";
      if (stack.empty()) break;
      EXPECT_EQ(els[stack.back()].name, trim(tag.substr(1))) << "mismatched closing tag";
      stack.pop_back();
      if (stack.empty()) root_closed = true;
      continue;
    }
    EXPECT_FALSE(root_closed) << "second root element " << tag;
    const bool empty = tag.ends_with("/");
    if (empty) tag.pop_back();
    static const std::regex name_re(R"(^\s*([A-Za-z_][\w:.-]*))");
    static const std::regex attr_re(R"re(([A-Za-z_][\w:.-]*)\s*=\s*"([^"<]*)")re");
    std::smatch m;
    EXPECT_TRUE(std::regex_search(tag, m, name_re)) << "bad tag " << tag;
    Element e;
    e.name = m[1];
    std::string rest = m.suffix();
    for (std::sregex_iterator it(rest.begin(), rest.end(), attr_re), end; it != end; ++it) {
      EXPECT_EQ(e.attrs.count((*it)[1]), 0u) << "duplicate attribute " << (*it)[1];
      e.attrs[(*it)[1]] = (*it)[2];
    }
    // everything in the tag must be attributes
    EXPECT_TRUE(trim(std::regex_replace(rest, attr_re, "")).empty()) << "junk in tag " << tag;
    e.parent = stack.empty() ? -1 : stack.back();
    els.push_back(e);
    const int id = int(els.size()) - 1;
    if (e.parent >= 0) els[e.parent].children.push_back(id);
    if (!empty) stack.push_back(id);
    else if (stack.empty()) root_closed = true;
  }
  EXPECT_TRUE(stack.empty()) << "unclosed elements";
  return els;
}

std::vector<int> find(const std::vector<Element>& els, const std::string& name) {
  std::vector<int> out;
  for (std::size_t k = 0; k < els.size(); ++k)
    if (els[k].name == name) out.push_back(int(k));
  return out;
}

int child(const std::vector<Element>& els, int parent, const std::string& name) {
  for (int c : els[parent].children)
    if (els[c].name == name) return c;
  return -1;
}

int grid_named(const std::vector<Element>& els, const std::string& name) {
  for (int g : find(els, "Grid"))
    if (els[g].attrs.count("Name") && els[g].attrs.at("Name") == name) return g;
  return -1;
}

int attribute_named(const std::vector<Element>& els, int grid, const std::string& name) {
  for (int c : els[grid].children)
    if (els[c].name == "Attribute" && els[c].attrs.at("Name") == name) return c;
  return -1;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

fs::path temp_dir(const std::string& tag) { return granmix::testing::empty_temp_dir("granmix_xdmf_" + tag); }

void check_item(const std::vector<Element>& els, int parent, const std::string& dims, const std::string& type,
                const std::string& precision, const std::string& ref) {
  const int d = child(els, parent, "DataItem");
  ASSERT_GE(d, 0);
  EXPECT_EQ(els[d].attrs.at("Dimensions"), dims);
  EXPECT_EQ(els[d].attrs.at("NumberType"), type);
  EXPECT_EQ(els[d].attrs.at("Precision"), precision);
  EXPECT_EQ(els[d].attrs.at("Format"), "HDF");
  EXPECT_EQ(els[d].text, ref);
}

// The DataItem under `parent` of the single frame of the (1, n, 3) dataset `ref`: the dataset
// itself as n x 3 values (no XDMF 2 HyperSlab: ParaView's Xdmf3 reader reads that as 0 points).
void check_frame(const std::vector<Element>& els, int parent, const std::string& n, const std::string& ref) {
  const int d = child(els, parent, "DataItem");
  ASSERT_GE(d, 0);
  EXPECT_EQ(els[d].attrs.count("ItemType"), 0u);
  EXPECT_EQ(els[d].children.size(), 0u);
  check_item(els, parent, n + " 3", "Float", "8", ref);
}

}  // namespace

TEST(Xdmf, PathNextToTheSnapshot) {
  EXPECT_EQ(xdmf_path_for("runs/x/state_nu0.8200.h5"), "runs/x/state_nu0.8200.xdmf");
  EXPECT_EQ(xdmf_path_for("a.h5"), "a.xdmf");
  EXPECT_EQ(xdmf_path_for("dir/noext"), "dir/noext.xdmf");
}

TEST(Xdmf, TextHasTheDimensionsAndDatasetPaths) {
  const Snapshot s = three(true);
  const auto els = parse(xdmf_text("state_nu0.8200.h5", s));
  ASSERT_FALSE(els.empty());
  EXPECT_EQ(els[0].name, "Xdmf");
  EXPECT_EQ(els[0].attrs.at("Version"), "3.0");
  ASSERT_EQ(find(els, "Domain").size(), 1u);

  const int g = grid_named(els, "particles");
  ASSERT_GE(g, 0);
  EXPECT_EQ(els[g].attrs.at("GridType"), "Uniform");
  const int t = child(els, g, "Topology");
  ASSERT_GE(t, 0);
  EXPECT_EQ(els[t].attrs.at("TopologyType"), "Polyvertex");
  EXPECT_EQ(els[t].attrs.at("NumberOfElements"), "3");
  const int conn = child(els, t, "DataItem");  // explicit connectivity: one vertex per particle
  ASSERT_GE(conn, 0);
  check_item(els, t, "3", "Int", "8", "state_nu0.8200.h5:/particles/trajectory/id");  // 0 ... N-1
  const int time = child(els, g, "Time");
  ASSERT_GE(time, 0);
  EXPECT_DOUBLE_EQ(std::stod(els[time].attrs.at("Value")), 2.5);

  const int geo = child(els, g, "Geometry");
  ASSERT_GE(geo, 0);
  EXPECT_EQ(els[geo].attrs.at("GeometryType"), "XYZ");
  check_frame(els, geo, "3", "state_nu0.8200.h5:/particles/trajectory/position/value");

  const int r = attribute_named(els, g, "radius");
  ASSERT_GE(r, 0);
  EXPECT_EQ(els[r].attrs.at("AttributeType"), "Scalar");
  EXPECT_EQ(els[r].attrs.at("Center"), "Node");
  check_item(els, r, "3", "Float", "8", "state_nu0.8200.h5:/particles/trajectory/radius");

  const int sp = attribute_named(els, g, "species");
  ASSERT_GE(sp, 0);
  EXPECT_EQ(els[sp].attrs.at("Center"), "Node");
  check_item(els, sp, "3", "Int", "4", "state_nu0.8200.h5:/particles/trajectory/species");

  const int v = attribute_named(els, g, "velocity");
  ASSERT_GE(v, 0);
  EXPECT_EQ(els[v].attrs.at("AttributeType"), "Vector");
  check_frame(els, v, "3", "state_nu0.8200.h5:/particles/trajectory/velocity/value");

  // the box is not in the particles' file (a glyph filter would draw its corners)
  EXPECT_LT(grid_named(els, "box"), 0);
  EXPECT_EQ(find(els, "Grid").size(), 1u);
}

TEST(Xdmf, BoxInItsOwnFile) {
  EXPECT_EQ(xdmf_box_path_for("runs/x/state_nu0.8200.h5"), "runs/x/state_nu0.8200_box.xdmf");
  const auto els = parse(xdmf_box_text(three(true)));
  // the periodic box as one hexahedron with the box lengths at the far corner
  const int b = grid_named(els, "box");
  ASSERT_GE(b, 0);
  const int bt = child(els, b, "Topology");
  ASSERT_GE(bt, 0);
  EXPECT_EQ(els[bt].attrs.at("TopologyType"), "Hexahedron");
  EXPECT_EQ(els[bt].attrs.at("NumberOfElements"), "1");
  const int bg = child(els, b, "Geometry");
  ASSERT_GE(bg, 0);
  const int bd = child(els, bg, "DataItem");
  ASSERT_GE(bd, 0);
  EXPECT_EQ(els[bd].attrs.at("Dimensions"), "8 3");
  EXPECT_EQ(els[bd].attrs.at("Format"), "XML");
  std::istringstream in(els[bd].text);
  std::vector<double> c((std::istream_iterator<double>(in)), std::istream_iterator<double>());
  ASSERT_EQ(c.size(), 24u);
  EXPECT_DOUBLE_EQ(c[18], 1e-2);  // corner 6 = (L_x, L_y, L_z)
  EXPECT_DOUBLE_EQ(c[19], 2e-2);
  EXPECT_DOUBLE_EQ(c[20], 3e-2);
}

TEST(Xdmf, NoVelocityAttributeWithoutVelocities) {
  const auto els = parse(xdmf_text("a.h5", three(false)));
  const int g = grid_named(els, "particles");
  ASSERT_GE(g, 0);
  EXPECT_LT(attribute_named(els, g, "velocity"), 0);
  EXPECT_GE(attribute_named(els, g, "radius"), 0);
}

TEST(Xdmf, FileNameIsEscaped) {
  const std::string text = xdmf_text("a&b<c>.h5", three(false));
  EXPECT_NE(text.find("a&amp;b&lt;c&gt;.h5:/particles/trajectory/position/value"), std::string::npos);
  parse(text);
}

TEST(Xdmf, WrittenAtomicallyNextToTheSnapshot) {
  const fs::path d = temp_dir("write");
  const fs::path h5 = d / "state_nu0.8200.h5";
  const Snapshot s = three(true);
  write_snapshot(h5.string(), s);
  write_xdmf(h5.string(), s);
  const fs::path x = d / "state_nu0.8200.xdmf";
  ASSERT_TRUE(fs::exists(x));
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    ++files;
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
  }
  EXPECT_EQ(files, 3u);
  EXPECT_EQ(read_file(d / "state_nu0.8200_box.xdmf"), xdmf_box_text(s));
  const std::string text = read_file(x);
  EXPECT_EQ(text, xdmf_text("state_nu0.8200.h5", s));  // bare name, not the directory
  const auto els = parse(text);
  EXPECT_EQ(els[0].name, "Xdmf");
  // the referenced snapshot reads back with the dimensions the XDMF declares
  const Snapshot back = read_snapshot(h5.string());
  EXPECT_EQ(back.size(), 3u);
  // writing again replaces the file
  Snapshot s2 = three(false);
  write_xdmf(h5.string(), s2);
  EXPECT_EQ(read_file(x), xdmf_text("state_nu0.8200.h5", s2));
  fs::remove_all(d);
}

TEST(Xdmf, NothingWrittenForABadSnapshotOrAnUnwritablePlace) {
  const fs::path d = temp_dir("bad");
  Snapshot bad = three(false);
  bad.radius[1] = -1.0;
  EXPECT_ANY_THROW(write_xdmf((d / "bad.h5").string(), bad));
  EXPECT_FALSE(fs::exists(d / "bad.xdmf"));
  EXPECT_THROW(write_xdmf((d / "missing_dir" / "x.h5").string(), three(false)), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(d));
  fs::remove_all(d);
}
