#pragma once
// The LASA handwriting data set (Khansari-Zadeh & Billard 2011, v2.0): loader for the user's copy of its
// `DataSet/` folder. The data is free for non-commercial academic use and may not be modified or
// redistributed, so this project ships the loader only, never the data.
//
// File format (MATLAB v5 .mat, one file per shape, <name>.mat):
//   dt     scalar, s
//   demos  1 x 7 cell (N x 1 is accepted too); each cell a 1 x 1 struct with
//          pos  2 x T positions (tablet units), vel 2 x T (forward difference, vel(:, end) = 0),
//          acc  2 x T, t 1 x T times [s] (strictly increasing), dt scalar [s]
// v2.0 has 30 shapes (26 single-pattern + Multi_Models_1..4), 7 demos of T = 1000 samples each; every demo
// ends at (0, 0) with zero velocity.
//
// Loading is strict: a missing folder or file, a file that is not a MAT file, a missing or non-numeric
// variable or field, wrong sizes, NaN/Inf or non-increasing t throw std::runtime_error "<file>: <field>:
// <problem>" (e.g. "Angle.mat: demos{3}.pos: expected 2 rows, found 3"). `acc` is only checked (sizes,
// finite) when present; nothing in the suite uses it.
#include <string>
#include <vector>

#include "andp/data/demonstrations.hpp"

namespace andp::lasa {

// All 30 shapes of v2.0, in the data set's (alphabetical) order; the first 26 are the single-pattern ones.
const std::vector<std::string>& shape_names();
const std::vector<std::string>& single_pattern_names();  // the 26 of the LPV-DS protocol
// BendedLine, Leaf_1, DoubleBendedLine: the recorded distance to the target grows along these demos, which
// no quadratic Lyapunov function (SEDS, LPV-DS QLF, ANDP) can follow; tables report them separately.
bool violates_quadratic_lyapunov(const std::string& name);

struct Shape {
  std::string name;  // file stem, e.g. "Angle"
  std::string path;  // file it was read from
  double dt = 0;     // the file's `dt` [s]
  // Demo ids 1..N in file order, state names "x", "y"; t = the file's t, x = pos (2 x T), and xdot = the
  // stored `vel` (2 x T, zero at the end), i.e. the velocities the LPV-DS protocol trains and scores on.
  // estimate_velocities() may replace xdot like for any other DemoSet.
  DemoSet demos;
  std::vector<double> demo_dt;  // per demo `dt` [s]
};

// Reads one shape's .mat file. The name is the file stem.
Shape load_shape(const std::string& mat_path);

// The shapes present in a DataSet folder: `names` are the shapes of shape_names() whose <name>.mat exists
// (in that order), `missing` the others. Throws if `dir` does not exist, is not a directory, or holds none
// of the 30 files (the message says where to get the data and how to point the suite at it).
struct Folder {
  std::string dir;
  std::vector<std::string> names, missing;
  std::string path(const std::string& name) const;  // dir/<name>.mat
};
Folder open_folder(const std::string& dir);

// Every factor-th sample (columns 0, factor, 2 factor, ...) of t, x and xdot of every demo: the "x2
// subsampling" of the LPV-DS protocol. Throws std::invalid_argument for factor < 1 or if a demo would keep
// fewer than 2 samples.
DemoSet subsample(const DemoSet& set, int factor);

// Writes `set` (2-D states, >= 1 demo) as a LASA-format MAT v5 file: pos = x, vel = xdot if it is 2 x T,
// else the forward difference with vel(:, end) = 0 (as the data set stores it), acc = forward difference of
// vel, t, per-demo dt = mean step, top-level dt = the first demo's. For tests and for trying the LASA
// driver on synthetic shapes; the real data is never written by this project. Throws std::runtime_error
// naming the path on failure.
void save_shape(const std::string& mat_path, const DemoSet& set);

// Where to get the data and how to point the suite at it (for error messages).
std::string data_help();

}  // namespace andp::lasa
