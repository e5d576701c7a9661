// The trajectory of a run (docs/format.md, "Trajectory file"): an H5MD 1.1 time series of
// the particles (positions, velocities, box) appended frame by frame, and an XDMF temporal
// collection beside it so that ParaView plays it. Code: src/io/trajectory.cpp.
//
// Each append opens the file, extends it by one frame and closes it again, so that between
// appends the file on disk is complete: readable while the run goes on and after it was
// interrupted. An append cut short by a kill loses that frame; if libhdf5 was writing its
// metadata then, the file cannot be read: it is moved aside (".damaged") and a new one started,
// with a warning.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "granmix/snapshot.hpp"

namespace granmix {

class TrajectoryWriter {
 public:
  /// The trajectory at `h5_path` (created at the first append) and its XDMF at
  /// xdmf_path_for(h5_path). Nothing is touched before the first append.
  explicit TrajectoryWriter(std::string h5_path);
  /// Appends `s` as the next frame. Frames of the file at times >= s.time are dropped first:
  /// they were recorded by an earlier attempt of the same run after the state it resumed
  /// from, so a resumed run continues the trajectory without duplicate frames. The particles
  /// (count, radii, species) must be those of the file; throws std::runtime_error otherwise or
  /// when the file cannot be written. Then rewrites the two XDMF files (atomically), or leaves
  /// that to a later append or flush_xdmf() (see there).
  void append(const Snapshot& s);
  /// Times (s) of the frames in the file now; empty when there is no file.
  std::vector<double> frame_times() const;
  const std::string& path() const { return path_; }
  /// Rewrites the XDMF files if frames were appended since they were last written (append()
  /// rewrites them at each of the first 32 frames, then when the trajectory grew by a tenth).
  void flush_xdmf();
  /// Flushes the XDMF (a failure is a warning on stderr).
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

 private:
  std::string path_;
  std::vector<double> times_;  // the frames appended by this writer's last append()
  std::vector<Vec3> boxes_;
  std::size_t n_ = 0;
  std::size_t xdmf_frames_ = 0;  // frames the XDMF files list
};

/// The times (s) of the frames of the trajectory file `h5_path`; throws when it is not one.
std::vector<double> trajectory_frame_times(const std::string& h5_path);

/// The XDMF 3 text of a trajectory of `n` particles stored in `h5_file` (as the XDMF refers to
/// it, normally the bare file name) with frames at `times`: a temporal collection "particles"
/// (Polyvertex, geometry frame k of position/value, node attributes radius, species, velocity).
/// The box is in trajectory_box_xdmf_text's file, so that a glyph filter never sees its corners.
std::string trajectory_xdmf_text(const std::string& h5_file, std::size_t n, const std::vector<double>& times);
/// The temporal collection "box" (one hexahedron per frame, inline) of xdmf_box_path_for(h5).
std::string trajectory_box_xdmf_text(const std::vector<double>& times, const std::vector<Vec3>& box_lengths);

}  // namespace granmix
