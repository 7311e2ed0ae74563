#pragma once
// Demonstrations: the demo set, velocity estimation, trimming of motionless heads/tails, and stacking into
// training arrays. The CSV file they are read from and written to: andp/data/demo_csv.hpp.
//
// Units: t in seconds; states in whatever units the file uses (the library never rescales them);
// velocities in state units per second.
#include <string>
#include <vector>

#include "andp/core/types.hpp"
#include "common/config_json.hpp"

namespace andp {

struct Demonstration {
  int id = 0;
  Vec t;     // T times [s], strictly increasing
  Mat x;     // d x T states (columns are samples)
  Mat xdot;  // d_c x T estimated velocities of the controlled part (filled by estimate_velocities)
  std::vector<std::string> images;  // per sample, from an `image` column if present (else empty)
  std::vector<std::vector<std::string>> extra_images;  // per extra `image*` column: per sample strings
  int samples() const { return static_cast<int>(t.size()); }
};

struct DemoSet {
  std::vector<std::string> state_names;        // d names from the header
  std::vector<std::string> extra_image_names;  // `image*` columns other than `image`, header order
  bool has_image_column = false;               // the header had a column named exactly `image`
  std::vector<Demonstration> demos;
  std::string source;  // file it came from (for error messages)
  int state_dim() const { return static_cast<int>(state_names.size()); }
  int total_samples() const;
};

struct VelocityConfig {
  int smoothing_window = 1;     // centred moving average of positions before differencing (odd, 1 = none)
  bool trim_motionless = true;  // drop head/tail samples where speed < trim_speed_fraction * peak speed
  double trim_speed_fraction = 0.01;
  bool zero_final_velocity = true;  // the last kept sample gets velocity 0 (it is the attractor)
};
ANDP_CONFIG_JSON(VelocityConfig, smoothing_window, trim_motionless, trim_speed_fraction, zero_final_velocity)

// Fills every demo's xdot (d_c x T) from the first `controlled_dim` state rows:
//  1. optional centred moving average of those rows (window shrinks symmetrically near the ends, so the
//     first and last positions are unchanged); x itself is NOT modified, only the differenced copy;
//  2. derivative of the quadratic through three neighbouring samples, with the real (possibly non-uniform)
//     time steps: central in the interior, one-sided at the ends (first order for a 2-sample demo); the
//     error is O(dt^2) everywhere. Velocity column j belongs to state column j (same instant);
//  3. optional trimming: drop the head before the first and the tail after the last sample whose speed
//     |xdot| >= trim_speed_fraction * peak speed, keeping one boundary sample on each side (where the
//     motion starts and where it stops); t, x, xdot and image columns are trimmed together. A demo that
//     decelerates smoothly loses its slow final approach too, so its last kept point can lie short of
//     where it ended (synthetic shapes: 0.01-0.25 units); take mean_final_point before this call to keep
//     the recorded end as the attractor;
//  4. optional zero velocity at the last kept sample.
// Throws std::invalid_argument for a bad controlled_dim / config, std::runtime_error (naming source and
// demo id) if a demo never moves while trimming or trimming would leave fewer than 2 samples.
void estimate_velocities(DemoSet& set, int controlled_dim, const VelocityConfig& cfg);

struct TrainingData {
  Mat x;                            // d x M states of all demos, in demo order
  Mat xdot;                         // d_c x M velocities, column m pairs with x column m
  std::vector<int> demo_of_sample;  // M entries: index into DemoSet::demos (not the id)
};

// Concatenates the demos (all, or those listed by index). Throws std::runtime_error if velocities were not
// estimated for this controlled_dim, std::invalid_argument for a bad controlled_dim or index.
TrainingData stack(const DemoSet& set, int controlled_dim);
TrainingData stack(const DemoSet& set, int controlled_dim, const std::vector<int>& demo_indices);

// Default attractor: mean of the demos' last points (first controlled_dim rows). Throws on an empty set.
Vec mean_final_point(const DemoSet& set, int controlled_dim);

}  // namespace andp
