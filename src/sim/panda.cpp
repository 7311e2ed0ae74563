#include "sim/panda.hpp"

#include <stdexcept>

namespace andp::sim {

PandaIndices PandaIndices::find(const Scene& scene) {
  PandaIndices idx;
  const mjModel* m = scene.model();
  for (int i = 0; i < kPandaDof; ++i) {
    const std::string n = std::to_string(i + 1);
    idx.joint[i] = scene.joint_id("joint" + n);
    if (m->jnt_type[idx.joint[i]] != mjJNT_HINGE)
      throw std::runtime_error("scene '" + scene.path() + "': joint" + n + " is not a hinge");
    idx.qpos[i] = m->jnt_qposadr[idx.joint[i]];
    idx.dof[i] = m->jnt_dofadr[idx.joint[i]];
    idx.actuator[i] = scene.actuator_id("actuator" + n);
    if (m->actuator_trnid[2 * idx.actuator[i]] != idx.joint[i])
      throw std::runtime_error("scene '" + scene.path() + "': actuator" + n + " does not drive joint" + n);
  }
  idx.tcp_site = scene.site_id("tcp");
  idx.hand_body = scene.body_id("hand");
  return idx;
}

}  // namespace andp::sim
