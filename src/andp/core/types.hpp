#pragma once
// The learner's vocabulary, in the manner of pinocchio's fwd.hpp: the Eigen aliases every interface uses and
// forward declarations of the main types, so that a header that only passes them around includes this
// instead of their definitions.
#include <Eigen/Core>

namespace andp {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using VecRef = Eigen::Ref<Vec>;
using ConstVecRef = Eigen::Ref<const Vec>;
using MatRef = Eigen::Ref<Mat>;
using ConstMatRef = Eigen::Ref<const Mat>;

class VelocityField;   // core/velocity_field.hpp: xdot_c = f(x), what every policy implements
class LiftedField;     // core/velocity_field.hpp: a policy whose state holds more than the demos' (DMP)
class WeightNetwork;   // core/weight_network.hpp: the network that mixes the systems
class Model;           // methods/model.hpp: a trained model of any method
class AndpModel;       // methods/andp/andp_model.hpp
class BcModel;         // methods/bc/bc_model.hpp
class SedsModel;       // methods/seds/seds.hpp
class LpvdsModel;      // methods/lpvds/lpvds.hpp
class DmpModel;        // methods/dmp/dmp.hpp
struct Demonstration;  // data/demonstrations.hpp: one recorded trajectory
struct DemoSet;        // data/demonstrations.hpp: the demonstrations of one file
struct MethodData;     // io/method_data.hpp: what a method's fit reads

}  // namespace andp
