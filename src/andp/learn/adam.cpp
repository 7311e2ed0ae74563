#include "andp/learn/adam.hpp"

namespace andp {

AdamW::AdamW(Eigen::Index num_params, const AdamSettings& settings)
    : s_(settings), m_(Vec::Zero(num_params)), v_(Vec::Zero(num_params)) {}

}  // namespace andp
