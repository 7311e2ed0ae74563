#pragma once
// What every method's trained model offers the rest of the learner (model files, the command line, the
// benchmark drivers), so that none of them switches on the method:
//   Model            dimensions, attractor, a fresh policy for the control loop, its model-file fields;
//   RegressionModel  the batched forward/backward that the one velocity-regression objective
//                    (learn/objective.hpp) trains, for methods fitted by gradient descent.
// Methods are registered by name in io/method_registry.cpp.
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/velocity_field.hpp"
#include "andp/core/weight_network.hpp"
#include "andp/methods/image_input.hpp"

namespace andp {

class Model : public std::enable_shared_from_this<Model> {
 public:
  virtual ~Model() = default;
  virtual std::string kind() const = 0;  // the method's registry name, the "kind" of its model files
  virtual int state_dim() const = 0;
  virtual int controlled_dim() const = 0;
  virtual const Vec& attractor() const = 0;
  virtual bool needs_image() const = 0;  // the network reads a camera picture
  // A fresh policy with its own workspace, sharing this model (which must be owned by a std::shared_ptr).
  // make_policy throws std::runtime_error for an image model, make_image_policy for a state model.
  virtual std::unique_ptr<VelocityField> make_policy() const = 0;
  virtual std::unique_ptr<ImageVelocityField> make_image_policy() const = 0;
  // Adds the method's fields to a model file object (dimensions, names, training and provenance are the
  // file's); the method's from_json in the registry reads them back bit for bit.
  virtual void write_fields(nlohmann::json& file) const = 0;

 protected:
  template <typename T>
  std::shared_ptr<const T> self() const {
    return std::static_pointer_cast<const T>(shared_from_this());
  }
  // The errors of make_policy on an image model and make_image_policy on a state model, in one wording.
  void require_state_model() const;
  void require_image_model() const;
};

// Scratch memory of one training caller, sized for a maximum batch.
class TrainWorkspace {
 public:
  virtual ~TrainWorkspace() = default;
};

class RegressionModel {
 public:
  virtual ~RegressionModel() = default;
  virtual int num_params() const = 0;
  virtual int controlled_dim() const = 0;
  virtual Vec decay_mask() const = 0;  // 1 where weight decay applies
  // precision: the arithmetic of the network's passes (Precision; the model's own algebra stays double).
  virtual std::unique_ptr<TrainWorkspace> make_train_workspace(int max_batch, Precision precision) const = 0;
  // xc: d_c x n positions, net_in: the network's input per sample -> pred (d_c x n), with explicit params.
  virtual void forward_train(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                             TrainWorkspace& ws, MatRef pred) const = 0;
  // Given dL/dpred of the last forward_train on ws, ADDS dL/dparams into grad.
  virtual void backward_train(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                              double* grad) const = 0;
  // Losses through a rollout (learn/rollout_loss.hpp) also need the gradient with respect to the inputs:
  // like backward_train, and WRITES dL/dxc (d_c x n) and dL/dnet_in (input_dim x n). Models that do not offer
  // it say so with has_input_gradient() == false; the default backward_train_inputs throws.
  virtual bool has_input_gradient() const { return false; }
  virtual void backward_train_inputs(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                                     double* grad, MatRef grad_xc, MatRef grad_net_in) const;
};

}  // namespace andp

namespace andp {

// Helpers for the methods' model-file fields: errors name the field. Vectors and matrices are written as
// json(v) and read in the form of common/eigen_json.hpp.
Vec read_json_vector(const nlohmann::json& j, const std::string& field, int expected_size);  // -1: any size
// The integer field, in [lo, hi]: a fraction, a string or a value out of range is an error naming the field.
int read_json_int(const nlohmann::json& j, const std::string& field, int lo = std::numeric_limits<int>::min(),
                  int hi = std::numeric_limits<int>::max());
std::unique_ptr<WeightNetwork> read_network_field(const nlohmann::json& file);  // the field "network"

}  // namespace andp
