#pragma once
// The sign of models/multitask_scene.xml: geom `sign` showing one of the materials sign_sine, sign_line,
// sign_curve. set_sign() writes geom_matid in the shared mjModel: every mjData (and renderer) of that model
// sees the change at its next render.
#include <array>
#include <string>

#include "common/config_json.hpp"
#include "sim/scene.hpp"

namespace andp::sim {

enum class Sign : int { kSine = 0, kLine = 1, kCurve = 2 };
constexpr int kNumSigns = 3;
const char* sign_name(Sign sign);  // "sine", "line", "curve"

struct SignBoardConfig {
  std::string geom = "sign";
  std::array<std::string, kNumSigns> materials = {"sign_sine", "sign_line", "sign_curve"};
};
ANDP_CONFIG_JSON(SignBoardConfig, geom, materials)

class SignBoard {
 public:
  // Throws naming the scene file and the missing geom/material.
  explicit SignBoard(Scene& scene, const SignBoardConfig& config = {});

  // index 0 = sine, 1 = line, 2 = curve; throws std::out_of_range otherwise.
  void set_sign(int index);
  void set_sign(Sign sign) { set_sign(static_cast<int>(sign)); }
  int sign() const;  // index of the material the geom shows now, -1 if another one
  int geom_id() const { return geom_; }
  int material_id(int index) const;

 private:
  mjModel* model_;
  SignBoardConfig config_;
  int geom_ = -1;
  std::array<int, kNumSigns> materials_{};
};

}  // namespace andp::sim
