// Pore bodies and throats of a periodic sphere packing from its regular (weighted Delaunay)
// triangulation (docs/pores.md describes the method and its validation). The implementation
// (src/pores) uses CGAL; this header does not include it, so that callers need not.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "granmix/snapshot.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

// ---------------------------------------------------------------------------------------------
// Closed-form geometry (src/pores/apollonius.cpp)

/// Sphere externally tangent to given spheres. `valid` is false when no sphere touching all of
/// them exists in the void (the spheres overlap so much that the gap is closed, or the
/// configuration is degenerate); `radius` is then 0 and `centre` is the best available point
/// (the weighted centroid for a degenerate input).
struct TangentSphere {
  Vec3 centre;
  double radius = 0;  ///< m
  bool valid = false;
};

/// The sphere touching four spheres (centres c, radii r) from outside: |x - c_i| = r_i + rho
/// for i = 0..3 (Apollonius' problem in 3D, solved as a 3x3 linear system plus one quadratic).
/// Of the two roots, the one whose centre lies inside the tetrahedron is taken, else the
/// smaller one; rho < 0 (a point inside all four spheres) means a closed pore.
TangentSphere tangent_sphere(const std::array<Vec3, 4>& c, const std::array<double, 4>& r);

/// Circle in the plane of three centres touching the three circles of radii r (the spheres'
/// great-circle sections, since the centres lie in the plane) from outside (2D Apollonius).
struct TangentCircle {
  Vec3 centre;
  Vec3 normal;        ///< unit normal of the plane, (c1 - c0) x (c2 - c0) normalised
  double radius = 0;  ///< m
  bool valid = false;
};
TangentCircle tangent_circle(const std::array<Vec3, 3>& c, const std::array<double, 3>& r);

/// Solid angle (sr) of the tetrahedron (p, a, b, c) at its vertex p (Van Oosterom & Strackee).
double solid_angle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// ---------------------------------------------------------------------------------------------
// Pore network

enum class PoreSpecies {
  kCoarse,  ///< species 0 (A) only: the coarse skeleton
  kAll,     ///< every particle
};

struct PoreOptions {
  PoreSpecies species = PoreSpecies::kAll;
  /// Merge adjacent tetrahedra whose pore spheres overlap strongly (docs/pores.md).
  bool merge = true;
  /// Thickness (m) of the shell of periodic images around the box; <= 0 picks it from the
  /// packing and widens it until every counted cell is certified (docs/pores.md).
  double shell = 0;
  /// A tetrahedron whose smallest height is below flat_tolerance x its longest edge is a
  /// degenerate sliver (no pore of its own; merged into one neighbour, docs/pores.md).
  double flat_tolerance = 1e-4;
};

/// A pore body: one tetrahedron, or several merged ones.
struct PoreBody {
  double radius = 0;        ///< m, largest inscribed sphere among its tetrahedra (0 if closed)
  Vec3 centre;              ///< m, centre of that sphere, wrapped into the box
  double void_volume = 0;   ///< m^3, tetrahedra minus the sphere sectors inside them
  double cell_volume = 0;   ///< m^3, total volume of its tetrahedra
  std::uint32_t cells = 0;  ///< number of tetrahedra
  bool open = false;        ///< radius > 0
};

/// A throat (constriction) between two pore bodies: one facet, or several facets between the
/// same two bodies whose throat circles overlap (e.g. the two halves of a square face).
struct PoreThroat {
  double radius = 0;         ///< m, radius of the largest throat circle (0 if closed)
  Vec3 centre;               ///< m, wrapped into the box
  Vec3 normal;               ///< unit normal of the facet plane, oriented from body[0] to body[1]
  std::array<std::uint32_t, 2> body{0, 0};  ///< indices into PoreNetwork::bodies
  std::uint32_t facets = 0;  ///< number of triangulation facets merged into it
  bool open = false;
};

struct PoreNetwork {
  std::vector<PoreBody> bodies;
  std::vector<PoreThroat> throats;
  std::size_t particles = 0;             ///< particles selected for the triangulation
  std::size_t hidden = 0;                ///< selected particles without a vertex (overlaps)
  std::vector<std::uint32_t> hidden_indices;  ///< their indices into the snapshot arrays
  std::size_t cells = 0;                 ///< tetrahedra of the periodic triangulation
  std::size_t facets = 0;                ///< triangles of the periodic triangulation
  std::size_t cells_without_sphere = 0;  ///< tetrahedra with no sphere touching all 4 spheres
  std::size_t clipped_cells = 0;         ///< tangent spheres clipped by a fifth particle
  std::size_t closed_bodies = 0;         ///< bodies of radius 0 (no void sphere at all)
  std::size_t flat_cells = 0;            ///< degenerate slivers (PoreOptions::flat_tolerance)
  double shell = 0;                      ///< m, image shell thickness that was certified
  std::size_t image_points = 0;          ///< points triangulated (particles + images)
  int attempts = 0;                      ///< triangulations built (shell widenings + 1)
  double box_volume = 0;                 ///< m^3
};

/// Builds the pore network of a periodic packing. Throws std::invalid_argument for fewer than
/// 4 selected particles, an empty species selection, or a radius >= L_min / 4.
PoreNetwork analyze_pores(const Snapshot& s, const PoreOptions& opt = {});

/// Parses "A" / "all" (also "coarse"); throws std::invalid_argument otherwise.
PoreSpecies parse_pore_species(const std::string& name);
std::string to_string(PoreSpecies s);

// ---------------------------------------------------------------------------------------------
// Statistics (src/pores/summary.cpp)

struct RadiusStats {
  std::size_t count = 0;
  double mean = 0, min = 0, max = 0;
  double q10 = 0, q25 = 0, q50 = 0, q75 = 0, q90 = 0;  ///< linear-interpolated quantiles
};
RadiusStats radius_stats(std::vector<double> radii);

/// Histogram of body radii on `bins` equal bins over [0, max radius]: number of bodies per bin
/// and void volume per bin, both normalised to fractions (sum 1 when non-empty).
struct RadiusHistogram {
  std::vector<double> edges;   ///< m, bins + 1 values
  std::vector<double> number;  ///< number fraction per bin
  std::vector<double> volume;  ///< void-volume fraction per bin
};
RadiusHistogram body_histogram(const PoreNetwork& net, int bins = 20);

/// How a fine particle of radius r_B fits the network: fraction of pore bodies that can host it
/// touching the walls (r_B <= r_body), the same weighted by void volume, and the fraction of
/// throats it can pass (r_B <= r_throat).
struct FineAccess {
  double bodies_hosting = 0;
  double volume_hosting = 0;
  double throats_passable = 0;
};
FineAccess fine_access(const PoreNetwork& net, double r_fine);

}  // namespace granmix
