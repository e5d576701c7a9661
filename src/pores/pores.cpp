// Pore network of a periodic packing from the regular triangulation of its spheres
// (weights r^2, i.e. the dual of the radical / power tessellation). docs/pores.md explains the
// periodic-image construction, the certificate that makes it exact, and the merging rule.
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "granmix/pores.hpp"

namespace granmix {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K, Vb0>;  // image id
using Cb0 = CGAL::Regular_triangulation_cell_base_3<K, CGAL::Triangulation_cell_base_3<K>,
                                                     CGAL::Discard_hidden_points>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<std::int32_t, K, Cb0>;  // class id cache
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using RT = CGAL::Regular_triangulation_3<K, Tds>;
using WPoint = K::Weighted_point_3;
using Cell = RT::Cell_handle;

constexpr std::int32_t kUnknown = -2;  // class id not computed yet
constexpr std::int32_t kMissing = -1;  // canonical copy not among the counted cells

/// One point of the non-periodic triangulation: particle `idx` (into the selection) shifted
/// by `shift` box lengths.
struct Image {
  std::uint32_t idx;
  std::int8_t shift[3];
};

/// (particle, shift) packed so that integer order = lexicographic order (idx, sx, sy, sz).
inline std::uint64_t code(std::uint32_t idx, int sx, int sy, int sz) {
  return (std::uint64_t(idx) << 24) | (std::uint64_t(sx + 128) << 16) |
         (std::uint64_t(sy + 128) << 8) | std::uint64_t(sz + 128);
}
constexpr std::uint64_t kZeroShift = (128u << 16) | (128u << 8) | 128u;

using CellKey = std::array<std::uint64_t, 4>;

/// Canonical form of a simplex of the periodic triangulation: its vertices as (particle,
/// shift) relative to the translation that moves the lexicographically smallest (particle,
/// shift) to shift 0. Two copies of one periodic cell have the same key; the copy with
/// translation 0 is the one counted.
struct Canonical {
  CellKey key;
  int t[3];  ///< translation of this copy (box lengths)
  bool counted() const { return t[0] == 0 && t[1] == 0 && t[2] == 0; }
};

Canonical canonical(const std::vector<Image>& img, const std::uint32_t* ids, int n) {
  Canonical c{};
  std::uint64_t best = ~std::uint64_t(0);
  int bi = 0;
  for (int k = 0; k < n; ++k) {
    const Image& m = img[ids[k]];
    const std::uint64_t v = code(m.idx, m.shift[0], m.shift[1], m.shift[2]);
    if (v < best) best = v, bi = k;
  }
  const Image& m0 = img[ids[bi]];
  for (int d = 0; d < 3; ++d) c.t[d] = m0.shift[d];
  for (int k = 0; k < 4; ++k) c.key[k] = ~std::uint64_t(0);
  for (int k = 0; k < n; ++k) {
    const Image& m = img[ids[k]];
    c.key[k] = code(m.idx, m.shift[0] - c.t[0], m.shift[1] - c.t[1], m.shift[2] - c.t[2]);
  }
  std::sort(c.key.begin(), c.key.begin() + n);
  return c;
}

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // smallest id is the root
  }
};

/// Smallest power of two >= x.
double pow2_ceil(double x) { return std::ldexp(1.0, std::ilogb(x) + 1); }

/// Per counted cell of the periodic triangulation.
struct CellData {
  std::array<std::uint32_t, 4> vertex;  ///< indices into the selection
  std::array<Vec3, 4> pos;              ///< image coordinates of this (counted) copy
  std::array<std::int32_t, 4> nb;       ///< class id of the neighbour opposite vertex k
  std::array<std::int8_t, 4> nb_mirror; ///< index in nb's canonical vertex order, see below
  TangentSphere sphere;
  double volume = 0, void_volume = 0;
};

struct Triangulated {
  std::vector<CellData> cells;
  std::size_t points = 0;  // particles + images triangulated
  bool ok = false;
  std::string why;  // reason the certificate failed
};

/// Orthocentre z and squared orthoradius R2 of four weighted points: |z - p_i|^2 - w_i = R2
/// for all i (the power sphere of the cell). Cramer's rule relative to p0; a nearly flat
/// tetrahedron (a sliver of a near-degenerate packing) falls back to CGAL's exact construction,
/// which always succeeds since a cell of a valid triangulation is never exactly flat.
void orthosphere(const std::array<Vec3, 4>& p, const std::array<double, 4>& w, Vec3& z,
                 double& R2) {
  const Vec3 m1 = 2.0 * (p[1] - p[0]), m2 = 2.0 * (p[2] - p[0]), m3 = 2.0 * (p[3] - p[0]);
  const Vec3 a23 = cross(m2, m3), a31 = cross(m3, m1), a12 = cross(m1, m2);
  const double det = dot(m1, a23);
  if (std::fabs(det) > 1e-6 * norm(m1) * norm(m2) * norm(m3)) {
    auto rhs = [&](int i) { return 0.25 * norm2(2.0 * (p[i] - p[0])) - (w[i] - w[0]); };
    const Vec3 zr = (rhs(1) * a23 + rhs(2) * a31 + rhs(3) * a12) / det;
    z = p[0] + zr;
    R2 = norm2(zr) - w[0];
    return;
  }
  using E = CGAL::Exact_predicates_exact_constructions_kernel;
  std::array<E::Weighted_point_3, 4> q;
  for (int k = 0; k < 4; ++k) q[k] = E::Weighted_point_3(E::Point_3(p[k].x, p[k].y, p[k].z), w[k]);
  const E kernel;
  const auto c = kernel.construct_weighted_circumcenter_3_object()(q[0], q[1], q[2], q[3]);
  const auto r2 = kernel.compute_squared_radius_smallest_orthogonal_sphere_3_object()(q[0], q[1], q[2], q[3]);
  z = {CGAL::to_double(c.x()), CGAL::to_double(c.y()), CGAL::to_double(c.z())};
  R2 = CGAL::to_double(r2);
}

Triangulated triangulate(const std::vector<Vec3>& x, const std::vector<double>& rad,
                         const Vec3& L, double shell) {
  Triangulated out;
  const std::size_t n = x.size();
  // Periodic images whose centre lies in [-shell, L + shell) on every axis.
  int kmax[3];
  for (int d = 0; d < 3; ++d) kmax[d] = int(std::ceil(shell / L[d])) + 1;
  if (std::max({kmax[0], kmax[1], kmax[2]}) > 60) {
    out.why = "image shell too thick";
    return out;
  }
  std::vector<Image> img;
  std::vector<std::pair<WPoint, std::uint32_t>> pts;
  img.reserve(n * 2);
  pts.reserve(n * 2);
  std::vector<std::pair<int, double>> ax[3];
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      ax[d].clear();
      for (int k = -kmax[d]; k <= kmax[d]; ++k) {
        const double v = x[i][d] + k * L[d];  // exact: snapped coordinates (see analyze_pores)
        if (v >= -shell && v < L[d] + shell) ax[d].push_back({k, v});
      }
    }
    const double w = rad[i] * rad[i];
    for (auto [kx, vx] : ax[0])
      for (auto [ky, vy] : ax[1])
        for (auto [kz, vz] : ax[2]) {
          const auto id = std::uint32_t(img.size());
          img.push_back({std::uint32_t(i), {std::int8_t(kx), std::int8_t(ky), std::int8_t(kz)}});
          pts.push_back({WPoint(K::Point_3(vx, vy, vz), w), id});
        }
  }
  out.points = pts.size();
  RT rt(pts.begin(), pts.end());  // spatially sorted insertion
  pts.clear();
  pts.shrink_to_fit();
  if (rt.dimension() != 3) {
    out.why = "triangulation is not three-dimensional";
    return out;
  }

  // Pass 1: counted copies (canonical translation 0), their keys and certificates.
  double w_max = 0;
  for (double r : rad) w_max = std::max(w_max, r * r);
  std::vector<std::pair<CellKey, std::uint32_t>> keys;
  std::vector<Cell> handles;
  double volume = 0;
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    std::uint32_t ids[4];
    for (int k = 0; k < 4; ++k) ids[k] = c->vertex(k)->info();
    const Canonical can = canonical(img, ids, 4);
    if (!can.counted()) {
      c->info() = kUnknown;
      continue;
    }
    const auto id = std::uint32_t(handles.size());
    c->info() = std::int32_t(id);
    handles.push_back(c);
    keys.push_back({can.key, id});
  }
  out.cells.resize(handles.size());
  for (std::size_t id = 0; id < handles.size(); ++id) {
    const Cell c = handles[id];
    CellData& cd = out.cells[id];
    std::array<double, 4> w;
    for (int k = 0; k < 4; ++k) {
      const auto& wp = c->vertex(k)->point();
      cd.pos[k] = {wp.x(), wp.y(), wp.z()};
      cd.vertex[k] = img[c->vertex(k)->info()].idx;
      w[k] = wp.weight();
    }
    // Certificate: no point outside the image set can conflict with this cell's orthosphere
    // (every such point lies beyond the shell, at distance >= D from the orthocentre).
    Vec3 z;
    double R2;
    orthosphere(cd.pos, w, z, R2);
    double D = std::numeric_limits<double>::infinity();
    for (int d = 0; d < 3; ++d) D = std::min({D, z[d] + shell, L[d] + shell - z[d]});
    if (!(D > 0 && D * D > (R2 + w_max) * (1 + 1e-9) + 1e-12 * w_max)) {
      out.why = "orthosphere reaches beyond the image shell";
      return out;
    }
    cd.volume = std::fabs(dot(cd.pos[1] - cd.pos[0], cross(cd.pos[2] - cd.pos[0],
                                                            cd.pos[3] - cd.pos[0]))) / 6;
    volume += cd.volume;
  }
  // Every periodic cell counted exactly once <=> counted volume = box volume.
  const double V = L.x * L.y * L.z;
  if (std::fabs(volume - V) > 1e-9 * V) {
    std::ostringstream s;
    s << "counted cells fill " << volume / V << " of the box";
    out.why = s.str();
    return out;
  }
  std::sort(keys.begin(), keys.end());
  auto class_of = [&](Cell c, Canonical* can_out) -> std::int32_t {
    if (rt.is_infinite(c)) return kMissing;
    std::uint32_t ids[4];
    for (int k = 0; k < 4; ++k) ids[k] = c->vertex(k)->info();
    const Canonical can = canonical(img, ids, 4);
    if (can_out) *can_out = can;
    if (c->info() >= 0) return c->info();
    auto it = std::lower_bound(keys.begin(), keys.end(), std::make_pair(can.key, std::uint32_t(0)));
    const std::int32_t id = (it != keys.end() && it->first == can.key) ? std::int32_t(it->second) : kMissing;
    c->info() = id;
    return id;
  };
  // Pass 2: adjacency. nb_mirror[k] identifies the facet on the neighbour's side in a
  // translation-independent way (its opposite vertex's code in the neighbour's canonical
  // frame), needed only to count a facet between a cell and its own periodic image once.
  for (std::size_t id = 0; id < handles.size(); ++id) {
    const Cell c = handles[id];
    CellData& cd = out.cells[id];
    for (int k = 0; k < 4; ++k) {
      const Cell nbh = c->neighbor(k);
      Canonical can;
      const std::int32_t nid = class_of(nbh, &can);
      if (nid < 0) {
        out.why = "neighbour of a counted cell is not counted";
        return out;
      }
      cd.nb[k] = nid;
      cd.nb_mirror[k] = -1;
      if (nid == std::int32_t(id)) {
        // Find which vertex of the canonical copy is opposite the shared facet.
        const Image& m = img[nbh->vertex(nbh->index(c))->info()];
        const std::uint64_t v = code(m.idx, m.shift[0] - can.t[0], m.shift[1] - can.t[1],
                                     m.shift[2] - can.t[2]);
        for (int j = 0; j < 4; ++j) {
          const Image& mj = img[c->vertex(j)->info()];
          if (code(mj.idx, mj.shift[0], mj.shift[1], mj.shift[2]) == v) cd.nb_mirror[k] = std::int8_t(j);
        }
      }
    }
  }
  out.ok = true;
  return out;
}

/// Periodic linked cells over the selected particles for clearance queries: the distance from
/// a point to the nearest particle surface, min_j |z - c_j| - r_j (minimum image).
class ClearanceGrid {
 public:
  ClearanceGrid(const Box& box, const std::vector<Vec3>& x, const std::vector<double>& r)
      : box_(box), x_(x), r_(r) {
    for (double v : r) r_max_ = std::max(r_max_, v);
    const double spacing = std::cbrt(box.volume() / double(x.size()));
    for (int d = 0; d < 3; ++d) {
      n_[d] = std::max(1, std::min(256, int(box.lengths()[d] / std::max(spacing, 1e-300))));
      h_[d] = box.lengths()[d] / n_[d];
    }
    start_.assign(std::size_t(n_[0]) * n_[1] * n_[2] + 1, 0);
    std::vector<std::uint32_t> cell(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) ++start_[(cell[i] = index(x[i])) + 1];
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(x.size());
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < x.size(); ++i) items_[fill[cell[i]]++] = std::uint32_t(i);
    stamp_.assign(start_.size() - 1, 0);
  }

  /// min(limit, distance from z to the nearest particle surface over all periodic images,
  /// i.e. min_j |minimum_image(z - c_j)| - r_j). Cells are visited in growing rings around z
  /// until no farther particle can beat the best value, so that a huge trial sphere is cut
  /// down by its nearest particle without scanning the box.
  double clearance(const Vec3& z0, double limit) const {
    const Vec3 z = box_.wrap(z0);
    int c0[3];
    for (int d = 0; d < 3; ++d) c0[d] = std::min(n_[d] - 1, std::max(0, int(z[d] / h_[d])));
    const int m_all = std::max({n_[0], n_[1], n_[2]}) / 2 + 1;  // rings cover every cell
    const double h_min = std::min({h_[0], h_[1], h_[2]});
    double best = limit;
    auto visit = [&](std::size_t cell) {
      for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
        const std::uint32_t i = items_[k];
        const double far = best + r_[i];
        if (far <= 0) continue;  // d - r_i >= -r_i >= best: cannot improve
        const Vec3 d = box_.minimum_image_wrapped(x_[i] - z);
        const double d2 = norm2(d);
        if (d2 < far * far) best = std::min(best, std::sqrt(d2) - r_[i]);
      }
    };
    ++epoch_;
    for (int m = 0; m <= m_all; ++m) {
      // Every unvisited cell is at Chebyshev offset >= m from z's cell, hence every particle
      // in it at least (m - 1) h_min away.
      if (m > 0 && (m - 1) * h_min >= best + r_max_) break;
      for (int a = -m; a <= m; ++a)
        for (int b = -m; b <= m; ++b)
          for (int c = -m; c <= m; ++c) {
            if (std::max({std::abs(a), std::abs(b), std::abs(c)}) != m) continue;
            const std::size_t cell = flat(wrap(c0[0] + a, 0), wrap(c0[1] + b, 1), wrap(c0[2] + c, 2));
            if (stamp_[cell] == epoch_) continue;  // a wrapped ring reaches a cell twice
            stamp_[cell] = epoch_;
            visit(cell);
          }
    }
    return best;
  }

 private:
  int wrap(int v, int d) const { return ((v % n_[d]) + n_[d]) % n_[d]; }
  std::size_t flat(int a, int b, int c) const { return (std::size_t(a) * n_[1] + b) * n_[2] + c; }
  std::uint32_t index(const Vec3& p) const {
    int k[3];
    for (int d = 0; d < 3; ++d) k[d] = std::min(n_[d] - 1, std::max(0, int(p[d] / h_[d])));
    return std::uint32_t(flat(k[0], k[1], k[2]));
  }
  const Box& box_;
  const std::vector<Vec3>& x_;
  const std::vector<double>& r_;
  double r_max_ = 0;
  int n_[3];
  double h_[3];
  std::vector<std::uint32_t> start_, items_;
  mutable std::vector<std::uint32_t> stamp_;  // cell visited in query epoch_ (one thread)
  mutable std::uint32_t epoch_ = 0;
};

}  // namespace

PoreSpecies parse_pore_species(const std::string& name) {
  if (name == "A" || name == "a" || name == "coarse") return PoreSpecies::kCoarse;
  if (name == "all") return PoreSpecies::kAll;
  throw std::invalid_argument("pores: --species must be A or all, not '" + name + "'");
}

std::string to_string(PoreSpecies s) { return s == PoreSpecies::kCoarse ? "A" : "all"; }

PoreNetwork analyze_pores(const Snapshot& s, const PoreOptions& opt) {
  PoreNetwork net;
  const Vec3 L0 = s.box.lengths();
  const double Lmin = s.box.min_length();
  if (s.radius.size() != s.size() || s.species.size() != s.size())
    throw std::invalid_argument("pores: position, radius and species arrays differ in length");
  std::vector<std::uint32_t> sel;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (opt.species == PoreSpecies::kAll || s.species[i] == 0) sel.push_back(std::uint32_t(i));
  if (sel.empty())
    throw std::invalid_argument(opt.species == PoreSpecies::kCoarse
                                    ? "pores: no particles of species A (0) in the snapshot"
                                    : "pores: the snapshot has no particles");
  if (sel.size() < 4) {
    std::ostringstream m;
    m << "pores: too few particles (" << sel.size() << " selected, at least 4 needed)";
    throw std::invalid_argument(m.str());
  }
  double r_max = 0;
  for (auto i : sel) {
    if (!(s.radius[i] > 0) || !std::isfinite(s.radius[i]))
      throw std::invalid_argument("pores: radius must be finite and > 0");
    r_max = std::max(r_max, s.radius[i]);
    const Vec3& p = s.position[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("pores: position must be finite");
  }
  if (r_max >= Lmin / 4) {
    std::ostringstream m;
    m << "pores: radius " << r_max << " m is too large for the box (must be < L_min/4 = "
      << Lmin / 4 << " m)";
    throw std::invalid_argument(m.str());
  }

  // Snap coordinates and box lengths to multiples of a power of two q ~ 2^-44 L_max, so that
  // every image x + k L is exact: copies of a cell are then exact translates of each other and
  // CGAL's symbolic perturbation (lexicographic order, translation invariant) triangulates
  // them identically. The shift is below 1e-13 L (docs/pores.md).
  const double Lmax = std::max({L0.x, L0.y, L0.z});
  const double q = std::ldexp(pow2_ceil(Lmax), -44);
  Vec3 L;
  for (int d = 0; d < 3; ++d) L[d] = std::nearbyint(L0[d] / q) * q;
  std::vector<Vec3> x(sel.size());
  std::vector<double> rad(sel.size());
  for (std::size_t k = 0; k < sel.size(); ++k) {
    Vec3 p = s.box.wrap(s.position[sel[k]]);
    for (int d = 0; d < 3; ++d) {
      p[d] = std::nearbyint(p[d] / q) * q;
      if (p[d] >= L[d]) p[d] -= L[d];
    }
    x[k] = p;
    rad[k] = s.radius[sel[k]];
  }
  const Box box(L);
  net.particles = sel.size();
  net.box_volume = box.volume();

  // Shell: a few mean spacings plus the largest radius, widened until certified.
  const double spacing = std::cbrt(box.volume() / double(sel.size()));
  double shell = opt.shell > 0 ? opt.shell : 3 * spacing + 3 * r_max;
  Triangulated tri;
  for (;;) {
    ++net.attempts;
    tri = triangulate(x, rad, L, shell);
    if (tri.ok) break;
    if (shell > 4 * Lmax)
      throw std::runtime_error("pores: could not certify the periodic triangulation (" + tri.why + ")");
    shell *= 1.5;
  }
  net.shell = shell;
  net.image_points = tri.points;
  auto& cells = tri.cells;
  const std::size_t nc = cells.size();
  net.cells = nc;

  // Hidden particles: no vertex of any counted cell.
  std::vector<std::uint8_t> seen(sel.size(), 0);
  for (const auto& c : cells)
    for (auto v : c.vertex) seen[v] = 1;
  for (std::size_t k = 0; k < sel.size(); ++k)
    if (!seen[k]) net.hidden_indices.push_back(sel[k]);
  net.hidden = net.hidden_indices.size();

  const ClearanceGrid grid(box, x, rad);
  // Pore sphere and void volume of every tetrahedron.
  for (auto& c : cells) {
    const std::array<double, 4> r{rad[c.vertex[0]], rad[c.vertex[1]], rad[c.vertex[2]],
                                  rad[c.vertex[3]]};
    c.sphere = tangent_sphere(c.pos, r);
    // In a regular triangulation of unequal spheres the Apollonius sphere of a cell is not
    // guaranteed to stay clear of the other particles (with equal radii it is: it lies inside
    // the empty circumsphere). Clip it to its clearance from every particle, so that it lies
    // in the void (a sphere at the same centre touching the nearest surface).
    if (c.sphere.valid) {
      const double clear = grid.clearance(c.sphere.centre, c.sphere.radius);
      if (clear < c.sphere.radius * (1 - 1e-12)) {
        ++net.clipped_cells;
        c.sphere.radius = std::max(clear, 0.0);
        c.sphere.valid = clear > 0;
      }
    }
    // Void = tetrahedron minus the sphere sectors at its vertices, Omega_i r_i^3 / 3
    // (sectors of overlapping spheres and sectors poking out of the tetrahedron are not
    // corrected: docs/pores.md).
    double solid = 0;
    for (int k = 0; k < 4; ++k) {
      const Vec3& p = c.pos[k];
      const Vec3& a = c.pos[(k + 1) % 4];
      const Vec3& b = c.pos[(k + 2) % 4];
      const Vec3& d = c.pos[(k + 3) % 4];
      solid += solid_angle(p, a, b, d) * r[k] * r[k] * r[k] / 3;
    }
    c.void_volume = c.volume - solid;
  }

  // Degenerate slivers: nearly flat tetrahedra (smallest height < flat_tolerance x longest
  // edge). In a near-degenerate packing (a jittered or rounded lattice) four nearly coplanar,
  // nearly concyclic centres can form such a cell. A sliver inside a polyhedron of cospherical
  // centres (a diagonal plane of a cube) has the polyhedron's pore sphere and is merged by the
  // rule below like any cell; a sliver that stands for the polygon between two such polyhedra
  // (the square face between two cubes) has a sphere of the facet's size that overlaps neither
  // side enough: it has no volume and is no pore of its own (see "absorbed" below).
  std::vector<std::uint8_t> flat(nc, 0);
  for (std::size_t i = 0; i < nc; ++i) {
    const auto& p = cells[i].pos;
    double l_max = 0, a_max = 0;
    for (int u = 0; u < 4; ++u) {
      for (int v = u + 1; v < 4; ++v) l_max = std::max(l_max, norm(p[u] - p[v]));
      const Vec3& a = p[(u + 1) % 4];
      a_max = std::max(a_max, 0.5 * norm(cross(p[(u + 2) % 4] - a, p[(u + 3) % 4] - a)));
    }
    const double h_min = 3 * cells[i].volume / a_max;
    if (h_min < opt.flat_tolerance * l_max) flat[i] = 1, ++net.flat_cells;
  }
  auto facet_circle = [&](std::size_t i, int k) {
    std::array<Vec3, 3> p;
    std::array<double, 3> r;
    for (int m = 0, q2 = 0; m < 4; ++m)
      if (m != k) p[q2] = cells[i].pos[m], r[q2] = rad[cells[i].vertex[m]], ++q2;
    return tangent_circle(p, r);
  };

  // Merging (Reboul, Vincens & Cambou 2008): adjacent tetrahedra whose inscribed spheres
  // overlap so much that the centre of one lies inside the other form one pore.
  UnionFind uf(nc);
  std::vector<std::uint8_t> joined(nc, 0);
  if (opt.merge) {
    for (std::size_t i = 0; i < nc; ++i) {
      const auto& a = cells[i].sphere;
      if (!a.valid) continue;
      for (int k = 0; k < 4; ++k) {
        const auto j = std::size_t(cells[i].nb[k]);
        if (j <= i) continue;
        const auto& b = cells[j].sphere;
        if (!b.valid) continue;
        const double d = norm(box.minimum_image(a.centre - b.centre));
        if (d < std::max(a.radius, b.radius)) {
          uf.unite(std::uint32_t(i), std::uint32_t(j));
          joined[i] = joined[j] = 1;
        }
      }
    }
  }
  // Absorbed cells: a tetrahedron without a sphere touching its four spheres (the Apollonius
  // sphere does not exist: the void of the cell opens towards a facet, or is closed), and a
  // sliver that joined nothing, is no pore of its own. A sphere growing in it leaves through
  // its widest throat, so it joins the neighbour behind that facet (one side only: joining
  // every side would fuse the pores a sliver separates). Its fallback size is that throat's
  // radius; a cell whose throats are all closed stays alone as a closed pore.
  std::vector<double> fallback(nc, 0.0);
  std::vector<Vec3> fallback_centre(nc);
  std::vector<std::uint8_t> absorbed(nc, 0);
  for (std::size_t i = 0; i < nc; ++i) {
    if (cells[i].sphere.valid && !(flat[i] && !joined[i])) continue;
    if (!cells[i].sphere.valid) ++net.cells_without_sphere;
    absorbed[i] = 1;
    std::int64_t best = -1;
    double best_r = 0;
    fallback_centre[i] = cells[i].sphere.centre;
    for (int k = 0; k < 4; ++k) {
      const auto j = std::size_t(cells[i].nb[k]);
      const TangentCircle t = facet_circle(i, k);
      if (!t.valid || j == i) continue;
      const bool better = best < 0 || t.radius > best_r ||
                          (t.radius == best_r && cells[j].sphere.radius > cells[std::size_t(best)].sphere.radius);
      if (better) best = std::int64_t(j), best_r = t.radius, fallback_centre[i] = t.centre;
    }
    // The fallback sphere (centred on that throat circle) must lie in the void as well.
    fallback[i] = best_r > 0 ? std::max(0.0, grid.clearance(fallback_centre[i], best_r)) : 0.0;
    if (opt.merge && best >= 0) uf.unite(std::uint32_t(i), std::uint32_t(best));
  }

  // Bodies. A body's sphere is the largest among its well-shaped cells with a tangent sphere,
  // else among its slivers with one, else the largest fallback (rank 2 > 1 > 0).
  std::vector<std::int32_t> body_of_root(nc, -1);
  std::vector<std::uint32_t> body(nc);
  std::vector<int> body_rank;
  for (std::size_t i = 0; i < nc; ++i) {
    const auto root = uf.find(std::uint32_t(i));
    if (body_of_root[root] < 0) {
      body_of_root[root] = std::int32_t(net.bodies.size());
      net.bodies.push_back({});
      body_rank.push_back(-1);
    }
    body[i] = std::uint32_t(body_of_root[root]);
    PoreBody& b = net.bodies[body[i]];
    const auto& sp = cells[i].sphere;
    const int rank = sp.valid ? (flat[i] ? 1 : 2) : 0;
    const double r = sp.valid ? sp.radius : fallback[i];
    int& br = body_rank[body[i]];
    if (rank > br || (rank == br && r > b.radius)) {
      br = rank;
      b.radius = r;
      b.centre = box.wrap(sp.valid ? sp.centre : fallback_centre[i]);
    }
    b.void_volume += cells[i].void_volume;
    b.cell_volume += cells[i].volume;
    ++b.cells;
  }
  for (auto& b : net.bodies) {
    b.open = b.radius > 0;
    if (!b.open) ++net.closed_bodies;
  }

  // Throats: facets between two different bodies. Each periodic facet is visited once: from
  // the cell with the smaller id, or, for a cell adjacent to its own image, from the facet
  // whose opposite vertex has the smaller index.
  struct FacetThroat {
    std::uint32_t a, b;  // bodies, a < b
    TangentCircle circle;
  };
  std::vector<FacetThroat> ft;
  for (std::size_t i = 0; i < nc; ++i) {
    for (int k = 0; k < 4; ++k) {
      const auto j = std::size_t(cells[i].nb[k]);
      if (j < i) continue;
      if (j == i && !(cells[i].nb_mirror[k] > k)) continue;
      ++net.facets;
      if (opt.merge && body[i] == body[j]) continue;  // inside a merged pore
      TangentCircle tc = facet_circle(i, std::int32_t(k));
      const Vec3& p0 = cells[i].pos[(k + 1) % 4];
      // Orient the normal from cell i (vertex k lies on its side) to cell j.
      if (dot(tc.normal, cells[i].pos[k] - p0) > 0) tc.normal = -tc.normal;
      std::uint32_t a = body[i], b = body[j];
      if (a > b) std::swap(a, b), tc.normal = -tc.normal;
      ft.push_back({a, b, tc});
    }
  }
  if (!opt.merge) {
    for (const auto& f : ft)
      net.throats.push_back({f.circle.radius, box.wrap(f.circle.centre), f.circle.normal,
                             {f.a, f.b}, 1, f.circle.valid});
    return net;
  }
  // Facets between the same two bodies whose throat circles overlap (centre of one inside the
  // other, the criterion used for bodies) are one throat, e.g. the two triangles of a square
  // face in a simple cubic lattice.
  std::vector<std::uint32_t> order(ft.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto u, auto v) {
    return std::tie(ft[u].a, ft[u].b, u) < std::tie(ft[v].a, ft[v].b, v);
  });
  UnionFind tf(ft.size());
  for (std::size_t g = 0; g < order.size();) {
    std::size_t e = g;
    while (e < order.size() && ft[order[e]].a == ft[order[g]].a && ft[order[e]].b == ft[order[g]].b) ++e;
    for (std::size_t u = g; u < e; ++u)
      for (std::size_t v = u + 1; v < e; ++v) {
        const auto& cu = ft[order[u]].circle;
        const auto& cv = ft[order[v]].circle;
        const double d = norm(box.minimum_image(cu.centre - cv.centre));
        const bool both_closed = !cu.valid && !cv.valid;
        if (both_closed || d < std::max(cu.radius, cv.radius)) tf.unite(order[u], order[v]);
      }
    g = e;
  }
  std::vector<std::int32_t> throat_of_root(ft.size(), -1);
  for (std::size_t u = 0; u < ft.size(); ++u) {
    const auto root = tf.find(std::uint32_t(u));
    if (throat_of_root[root] < 0) {
      throat_of_root[root] = std::int32_t(net.throats.size());
      net.throats.push_back({});
    }
    PoreThroat& t = net.throats[std::size_t(throat_of_root[root])];
    const auto& c = ft[u].circle;
    if (t.facets == 0 || c.radius > t.radius) {
      t.radius = c.radius;
      t.centre = box.wrap(c.centre);
      t.normal = c.normal;
    }
    t.body = {ft[u].a, ft[u].b};
    t.open = t.open || c.valid;
    ++t.facets;
  }
  return net;
}

}  // namespace granmix
