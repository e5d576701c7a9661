// Pore network of a periodic packing from the regular triangulation of its spheres
// (weights r^2, i.e. the dual of the radical / power tessellation). docs/pores.md explains the
// periodic-image construction, the certificate that makes it exact, and the merging rule.
// analyze_pores is the list of phases below, in order; the triangulation itself (all of the
// CGAL code) is in triangulation.cpp, the clearance queries in cell_grid.cpp.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "granmix/pores.hpp"
#include "pores/cell_grid.hpp"
#include "pores/triangulation.hpp"

namespace granmix {
namespace {

using pores_detail::CellData;
using pores_detail::ClearanceGrid;
using pores_detail::Triangulated;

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

/// The particles the analysis triangulates.
struct Selection {
  std::vector<std::uint32_t> index;  ///< into the snapshot arrays
  double r_max = 0;                  ///< m, largest selected radius
};

/// The selected particles with coordinates and box lengths on a common power-of-two lattice.
struct Packing {
  Vec3 L;                   ///< m, snapped box lengths
  Box box;                  ///< the box of lengths L
  double L_max = 0;         ///< m, largest box length before snapping
  std::vector<Vec3> x;      ///< m, snapped centres wrapped into [0, L)
  std::vector<double> rad;  ///< m, radii
};

/// Per-cell flags and fallback spheres shared by the merging phases.
struct CellClasses {
  std::vector<std::uint8_t> flat;    ///< degenerate sliver
  std::vector<std::uint8_t> joined;  ///< merged with a neighbour by the overlap rule
  std::vector<double> fallback;      ///< m, fallback radius of a cell without a pore of its own
  std::vector<Vec3> fallback_centre; ///< m, centre of that fallback sphere (image coordinates)
  UnionFind uf;                      ///< cells -> pores
  explicit CellClasses(std::size_t nc)
      : flat(nc, 0), joined(nc, 0), fallback(nc, 0.0), fallback_centre(nc), uf(nc) {}
};

/// One facet between two different bodies: a throat before throats are merged.
struct FacetThroat {
  std::uint32_t a, b;  ///< bodies, a < b
  TangentCircle circle;
};

/// Picks the particles of the requested species and checks the input the method needs (finite
/// data, at least 4 particles, r_max < L_min / 4); throws std::invalid_argument otherwise.
Selection select_particles(const Snapshot& s, const PoreOptions& opt) {
  const double Lmin = s.box.min_length();
  if (s.radius.size() != s.size() || s.species.size() != s.size())
    throw std::invalid_argument("pores: position, radius and species arrays differ in length");
  Selection sel;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (opt.species == PoreSpecies::kAll || s.species[i] == 0) sel.index.push_back(std::uint32_t(i));
  if (sel.index.empty())
    throw std::invalid_argument(opt.species == PoreSpecies::kCoarse
                                    ? "pores: no particles of species A (0) in the snapshot"
                                    : "pores: the snapshot has no particles");
  if (sel.index.size() < 4) {
    std::ostringstream m;
    m << "pores: too few particles (" << sel.index.size() << " selected, at least 4 needed)";
    throw std::invalid_argument(m.str());
  }
  for (auto i : sel.index) {
    if (!(s.radius[i] > 0) || !std::isfinite(s.radius[i]))
      throw std::invalid_argument("pores: radius must be finite and > 0");
    sel.r_max = std::max(sel.r_max, s.radius[i]);
    const Vec3& p = s.position[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("pores: position must be finite");
  }
  if (sel.r_max >= Lmin / 4) {
    std::ostringstream m;
    m << "pores: radius " << sel.r_max << " m is too large for the box (must be < L_min/4 = "
      << Lmin / 4 << " m)";
    throw std::invalid_argument(m.str());
  }
  return sel;
}

/// Snaps coordinates and box lengths to multiples of a power of two q ~ 2^-44 L_max, so that
/// every image x + k L is exact: copies of a cell are then exact translates of each other and
/// CGAL's symbolic perturbation (lexicographic order, translation invariant) triangulates
/// them identically. The shift is below 1e-13 L (docs/pores.md).
Packing snap_to_lattice(const Snapshot& s, const Selection& sel) {
  Packing pk;
  const Vec3 L0 = s.box.lengths();
  pk.L_max = std::max({L0.x, L0.y, L0.z});
  const double q = std::ldexp(pow2_ceil(pk.L_max), -44);
  for (int d = 0; d < 3; ++d) pk.L[d] = std::nearbyint(L0[d] / q) * q;
  pk.x.resize(sel.index.size());
  pk.rad.resize(sel.index.size());
  for (std::size_t k = 0; k < sel.index.size(); ++k) {
    Vec3 p = s.box.wrap(s.position[sel.index[k]]);
    for (int d = 0; d < 3; ++d) {
      p[d] = std::nearbyint(p[d] / q) * q;
      if (p[d] >= pk.L[d]) p[d] -= pk.L[d];
    }
    pk.x[k] = p;
    pk.rad[k] = s.radius[sel.index[k]];
  }
  pk.box = Box(pk.L);
  return pk;
}

/// Triangulates with an image shell of a few mean spacings plus the largest radius (or the
/// user's shell), widened by 1.5 until every cell is certified; records shell and attempts.
Triangulated triangulate_certified(const Packing& pk, double r_max, const PoreOptions& opt,
                                   PoreNetwork& net) {
  const double spacing = std::cbrt(pk.box.volume() / double(pk.x.size()));
  double shell = opt.shell > 0 ? opt.shell : 3 * spacing + 3 * r_max;
  Triangulated tri;
  for (;;) {
    ++net.attempts;
    tri = pores_detail::triangulate(pk.x, pk.rad, pk.L, shell);
    if (tri.ok) break;
    if (shell > 4 * pk.L_max)
      throw std::runtime_error("pores: could not certify the periodic triangulation (" + tri.why + ")");
    shell *= 1.5;
  }
  net.shell = shell;
  net.image_points = tri.points;
  net.cells = tri.cells.size();
  return tri;
}

/// Selected particles that are no vertex of any cell (hidden: their power cell is empty).
void list_hidden(const Selection& sel, const std::vector<CellData>& cells, PoreNetwork& net) {
  std::vector<std::uint8_t> seen(sel.index.size(), 0);
  for (const auto& c : cells)
    for (auto v : c.vertex) seen[v] = 1;
  for (std::size_t k = 0; k < sel.index.size(); ++k)
    if (!seen[k]) net.hidden_indices.push_back(sel.index[k]);
  net.hidden = net.hidden_indices.size();
}

/// Pore sphere of every cell, clipped to the void, and its void volume.
void cell_spheres(const Packing& pk, const ClearanceGrid& grid, std::vector<CellData>& cells,
                  PoreNetwork& net) {
  for (auto& c : cells) {
    const std::array<double, 4> r{pk.rad[c.vertex[0]], pk.rad[c.vertex[1]], pk.rad[c.vertex[2]],
                                  pk.rad[c.vertex[3]]};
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
}

/// Degenerate slivers: nearly flat tetrahedra (smallest height < flat_tolerance x longest
/// edge). In a near-degenerate packing (a jittered or rounded lattice) four nearly coplanar,
/// nearly concyclic centres can form such a cell. A sliver inside a polyhedron of cospherical
/// centres (a diagonal plane of a cube) has the polyhedron's pore sphere and is merged by the
/// overlap rule like any cell; a sliver that stands for the polygon between two such polyhedra
/// (the square face between two cubes) has a sphere of the facet's size that overlaps neither
/// side enough: it has no volume and is no pore of its own (absorb_cells).
void mark_slivers(const std::vector<CellData>& cells, double flat_tolerance, CellClasses& cls,
                  PoreNetwork& net) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& p = cells[i].pos;
    double l_max = 0, a_max = 0;
    for (int u = 0; u < 4; ++u) {
      for (int v = u + 1; v < 4; ++v) l_max = std::max(l_max, norm(p[u] - p[v]));
      const Vec3& a = p[(u + 1) % 4];
      a_max = std::max(a_max, 0.5 * norm(cross(p[(u + 2) % 4] - a, p[(u + 3) % 4] - a)));
    }
    const double h_min = 3 * cells[i].volume / a_max;
    if (h_min < flat_tolerance * l_max) cls.flat[i] = 1, ++net.flat_cells;
  }
}

/// Throat circle of the facet of cell i opposite its vertex k.
TangentCircle facet_circle(const std::vector<CellData>& cells, const std::vector<double>& rad,
                           std::size_t i, int k) {
  std::array<Vec3, 3> p;
  std::array<double, 3> r;
  for (int m = 0, q2 = 0; m < 4; ++m)
    if (m != k) p[q2] = cells[i].pos[m], r[q2] = rad[cells[i].vertex[m]], ++q2;
  return tangent_circle(p, r);
}

/// Overlap rule (Reboul, Vincens & Cambou 2008): adjacent tetrahedra whose inscribed spheres
/// overlap so much that the centre of one lies inside the other form one pore.
void merge_overlapping(const Box& box, const std::vector<CellData>& cells, CellClasses& cls) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& a = cells[i].sphere;
    if (!a.valid) continue;
    for (int k = 0; k < 4; ++k) {
      const auto j = std::size_t(cells[i].nb[k]);
      if (j <= i) continue;
      const auto& b = cells[j].sphere;
      if (!b.valid) continue;
      const double d = norm(box.minimum_image(a.centre - b.centre));
      if (d < std::max(a.radius, b.radius)) {
        cls.uf.unite(std::uint32_t(i), std::uint32_t(j));
        cls.joined[i] = cls.joined[j] = 1;
      }
    }
  }
}

/// Absorbed cells: a tetrahedron without a sphere touching its four spheres (the Apollonius
/// sphere does not exist: the void of the cell opens towards a facet, or is closed), and a
/// sliver that joined nothing, is no pore of its own. A sphere growing in it leaves through
/// its widest throat, so it joins the neighbour behind that facet (one side only: joining
/// every side would fuse the pores a sliver separates). Its fallback size is that throat's
/// radius; a cell whose throats are all closed stays alone as a closed pore.
void absorb_cells(const Packing& pk, const ClearanceGrid& grid, const std::vector<CellData>& cells,
                  bool merge, CellClasses& cls, PoreNetwork& net) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].sphere.valid && !(cls.flat[i] && !cls.joined[i])) continue;
    if (!cells[i].sphere.valid) ++net.cells_without_sphere;
    std::int64_t best = -1;
    double best_r = 0;
    cls.fallback_centre[i] = cells[i].sphere.centre;
    for (int k = 0; k < 4; ++k) {
      const auto j = std::size_t(cells[i].nb[k]);
      const TangentCircle t = facet_circle(cells, pk.rad, i, k);
      if (!t.valid || j == i) continue;
      const bool better = best < 0 || t.radius > best_r ||
                          (t.radius == best_r && cells[j].sphere.radius > cells[std::size_t(best)].sphere.radius);
      if (better) best = std::int64_t(j), best_r = t.radius, cls.fallback_centre[i] = t.centre;
    }
    // The fallback sphere (centred on that throat circle) must lie in the void as well.
    cls.fallback[i] = best_r > 0 ? std::max(0.0, grid.clearance(cls.fallback_centre[i], best_r)) : 0.0;
    if (merge && best >= 0) cls.uf.unite(std::uint32_t(i), std::uint32_t(best));
  }
}

/// One body per class of cells. A body's sphere is the largest among its well-shaped cells
/// with a tangent sphere, else among its slivers with one, else the largest fallback (rank
/// 2 > 1 > 0). Returns the body of every cell.
std::vector<std::uint32_t> build_bodies(const Box& box, const std::vector<CellData>& cells,
                                        CellClasses& cls, PoreNetwork& net) {
  const std::size_t nc = cells.size();
  std::vector<std::int32_t> body_of_root(nc, -1);
  std::vector<std::uint32_t> body(nc);
  std::vector<int> body_rank;
  for (std::size_t i = 0; i < nc; ++i) {
    const auto root = cls.uf.find(std::uint32_t(i));
    if (body_of_root[root] < 0) {
      body_of_root[root] = std::int32_t(net.bodies.size());
      net.bodies.push_back({});
      body_rank.push_back(-1);
    }
    body[i] = std::uint32_t(body_of_root[root]);
    PoreBody& b = net.bodies[body[i]];
    const auto& sp = cells[i].sphere;
    const int rank = sp.valid ? (cls.flat[i] ? 1 : 2) : 0;
    const double r = sp.valid ? sp.radius : cls.fallback[i];
    int& br = body_rank[body[i]];
    if (rank > br || (rank == br && r > b.radius)) {
      br = rank;
      b.radius = r;
      b.centre = box.wrap(sp.valid ? sp.centre : cls.fallback_centre[i]);
    }
    b.void_volume += cells[i].void_volume;
    b.cell_volume += cells[i].volume;
    ++b.cells;
  }
  for (auto& b : net.bodies) {
    b.open = b.radius > 0;
    if (!b.open) ++net.closed_bodies;
  }
  return body;
}

/// Facets between two different bodies (every facet when not merging), with their throat
/// circles, and the count of all facets. Each periodic facet is visited once: from the cell
/// with the smaller id, or, for a cell adjacent to its own image, from the facet whose
/// opposite vertex has the smaller index.
std::vector<FacetThroat> facet_throats(const Packing& pk, const std::vector<CellData>& cells,
                                       const std::vector<std::uint32_t>& body, bool merge,
                                       PoreNetwork& net) {
  std::vector<FacetThroat> ft;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    for (int k = 0; k < 4; ++k) {
      const auto j = std::size_t(cells[i].nb[k]);
      if (j < i) continue;
      if (j == i && !(cells[i].nb_mirror[k] > k)) continue;
      ++net.facets;
      if (merge && body[i] == body[j]) continue;  // inside a merged pore
      TangentCircle tc = facet_circle(cells, pk.rad, i, std::int32_t(k));
      const Vec3& p0 = cells[i].pos[(k + 1) % 4];
      // Orient the normal from cell i (vertex k lies on its side) to cell j.
      if (dot(tc.normal, cells[i].pos[k] - p0) > 0) tc.normal = -tc.normal;
      std::uint32_t a = body[i], b = body[j];
      if (a > b) std::swap(a, b), tc.normal = -tc.normal;
      ft.push_back({a, b, tc});
    }
  }
  return ft;
}

/// Without merging, every facet is a throat.
void facets_as_throats(const Box& box, const std::vector<FacetThroat>& ft, PoreNetwork& net) {
  for (const auto& f : ft)
    net.throats.push_back({f.circle.radius, box.wrap(f.circle.centre), f.circle.normal,
                           {f.a, f.b}, 1, f.circle.valid});
}

/// Facets between the same two bodies whose throat circles overlap (centre of one inside the
/// other, the criterion used for bodies) are one throat, e.g. the two triangles of a square
/// face in a simple cubic lattice; the throat takes the largest circle.
void merge_throats(const Box& box, const std::vector<FacetThroat>& ft, PoreNetwork& net) {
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
}

}  // namespace

PoreSpecies parse_pore_species(const std::string& name) {
  if (name == "A" || name == "a" || name == "coarse") return PoreSpecies::kCoarse;
  if (name == "all") return PoreSpecies::kAll;
  throw std::invalid_argument("pores: --species must be A or all, not '" + name + "'");
}

std::string to_string(PoreSpecies s) { return s == PoreSpecies::kCoarse ? "A" : "all"; }

PoreNetwork analyze_pores(const Snapshot& s, const PoreOptions& opt) {
  PoreNetwork net;
  // The particles to triangulate (species filter); rejects input the method cannot handle.
  const Selection sel = select_particles(s, opt);
  // Coordinates on a power-of-two lattice, so that periodic images are exact translates.
  const Packing pk = snap_to_lattice(s, sel);
  net.particles = sel.index.size();
  net.box_volume = pk.box.volume();
  // The periodic regular triangulation, its image shell widened until certified exact.
  Triangulated tri = triangulate_certified(pk, sel.r_max, opt, net);
  std::vector<CellData>& cells = tri.cells;
  // Particles without a vertex: overlaps hide them, so they bound no pore (reported).
  list_hidden(sel, cells, net);
  // Pore sphere (clipped to the void) and void volume of each cell: the candidate bodies.
  const ClearanceGrid grid(pk.box, pk.x, pk.rad);
  cell_spheres(pk, grid, cells, net);
  // Nearly flat cells, which must not stand as pores or set a pore's size on their own.
  CellClasses cls(cells.size());
  mark_slivers(cells, opt.flat_tolerance, cls, net);
  // Adjacent cells whose spheres overlap strongly hold one pore: unite them.
  if (opt.merge) merge_overlapping(pk.box, cells, cls);
  // Cells without a pore of their own join the neighbour behind their widest throat.
  absorb_cells(pk, grid, cells, opt.merge, cls, net);
  // One body per class of cells, sized by the best sphere among them.
  const std::vector<std::uint32_t> body = build_bodies(pk.box, cells, cls, net);
  // Facets between different bodies with their throat circles: the candidate throats.
  const std::vector<FacetThroat> ft = facet_throats(pk, cells, body, opt.merge, net);
  // Throats: one per facet, or overlapping facets between the same two bodies as one.
  if (opt.merge)
    merge_throats(pk.box, ft, net);
  else
    facets_as_throats(pk.box, ft, net);
  return net;
}

}  // namespace granmix
