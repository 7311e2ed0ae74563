#include "sim/sign_board.hpp"

#include <stdexcept>

namespace andp::sim {

const char* sign_name(Sign sign) {
  switch (sign) {
    case Sign::kSine:
      return "sine";
    case Sign::kLine:
      return "line";
    case Sign::kCurve:
      return "curve";
  }
  return "?";
}

SignBoard::SignBoard(Scene& scene, const SignBoardConfig& config) : model_(scene.model()), config_(config) {
  geom_ = scene.geom_id(config.geom);
  for (int i = 0; i < kNumSigns; ++i) materials_[i] = scene.material_id(config.materials[i]);
}

void SignBoard::set_sign(int index) {
  if (index < 0 || index >= kNumSigns)
    throw std::out_of_range("SignBoard::set_sign: index " + std::to_string(index) + " not in [0, 2]");
  model_->geom_matid[geom_] = materials_[index];
}

int SignBoard::sign() const {
  for (int i = 0; i < kNumSigns; ++i)
    if (model_->geom_matid[geom_] == materials_[i]) return i;
  return -1;
}

int SignBoard::material_id(int index) const {
  if (index < 0 || index >= kNumSigns)
    throw std::out_of_range("SignBoard::material_id: index " + std::to_string(index) + " not in [0, 2]");
  return materials_[index];
}

}  // namespace andp::sim
