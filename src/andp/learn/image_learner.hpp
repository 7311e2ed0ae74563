#pragma once
// Training of the image policies: like train_andp / train_bc, with the network input [pixels; x_c] per sample
// (image_network_input). The Cnn's pixel and x_c normalisation is fitted on the training data; the ANDP's
// A_i start at the data's convergence rate; the baseline's outputs are in units of the velocities' RMS.
#include <iosfwd>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "andp/core/cnn.hpp"
#include "andp/learn/learner.hpp"
#include "andp/learn/trainer.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "common/config_json.hpp"

namespace andp {

struct ImageLearnerConfig {
  // Trunk and head. controlled_dim and outputs are set by the learner (d_c; N for the ANDP, d_c for the
  // baseline). The paper's networks: ANDP fc {512, 256, 128, 64} -> N; plain CNN fc {..., 64, 32} -> d_c.
  CnnConfig cnn;
  int num_systems = 8;                              // N (ANDP only)
  std::string loss_weighting = "inverse_variance";  // or "uniform"
  double eps_fraction = 0.1;                        // see LearnerConfig
  // x_c scaling of the network input: "isotropic" (one scale, the widest axis's std) or "per_dimension".
  // Isotropic by default: see Cnn::XcScaling for the measured reason.
  std::string xc_scaling = "isotropic";
  // Noise injection on the network's copy of x_c (std per axis, in x_c units; 0 = off): the network's
  // input becomes [pixels; x_c + n], n ~ N(0, s^2 I) drawn once per sample from `seed`, while the linear
  // systems keep the exact x_c. With three demos x_c alone tells the tasks apart almost everywhere, so the
  // network can ignore the sign; blurring x_c by a few centimetres makes the picture the cue for the task
  // and leaves x_c the cue for progress along it.
  double network_xc_noise = 0.0;
  // Learn the Lyapunov metric P = R^T R with the systems (ANDP only), as LearnerConfig::learned_metric. With
  // V = |x_c - x*|^2 (false) no ANDP can follow a demo whose distance to x* grows for a while: the multi-task
  // sine's does by 47 mm during its second dip, and the fitted dip then stops at z = 0.41 m where the demo
  // reaches 0.33 m (training loss 0.070 vs 0.018 with the metric, seed 2).
  bool learned_metric = true;
  // Corrective copies (ANDP only), as LearnerConfig's: each copy repeats every sample (same picture) with x_c
  // displaced by N(0, (corrective_noise x std_d)^2) per dimension and the target velocity pulled back by
  // corrective_gain x rate x the displacement. 0 copies = off; each copy adds the data once more to training.
  int corrective_copies = 2;
  double corrective_noise = 0.1;
  double corrective_gain = 4.0;
  // Weight of the (1 - cos) term of the loss (objective.hpp); 0 = off. Off for images, unlike states: at 1
  // the multi-task curve's own demo start, replayed on the arm, ended 21 cm short after 15 s (seed 1).
  double direction_weight = 0.0;
  uint64_t seed = 1;  // network initialisation
};
ANDP_CONFIG_JSON(ImageLearnerConfig, cnn, num_systems, loss_weighting, eps_fraction, xc_scaling,
                 network_xc_noise, learned_metric, corrective_copies, corrective_noise, corrective_gain,
                 direction_weight, seed)

// xc: d_c x M positions, pixels: (H*W) x M images of the same instants (cnn.height x cnn.width, training
// units), xdot: d_c x M velocities, attractor: d_c. Throws std::invalid_argument on inconsistent sizes or
// NaN/Inf.
Learned<AndpModel> train_image_andp(const Mat& xc, const Mat& pixels, const Mat& xdot, const Vec& attractor,
                                    const ImageLearnerConfig& lc, const TrainerConfig& tc, std::ostream* log);
Learned<BcModel> train_image_bc(const Mat& xc, const Mat& pixels, const Mat& xdot, const Vec& attractor,
                                const ImageLearnerConfig& lc, const TrainerConfig& tc, std::ostream* log);

}  // namespace andp
