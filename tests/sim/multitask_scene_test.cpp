// The multi-task scene: needs the sign textures (models/textures/, from the renderer branch); skipped while
// they are absent.
#include <cmath>

#include <gtest/gtest.h>

#include "sim/panda_sim.hpp"
#include "sim/sign_board.hpp"
#include "sim_test_support.hpp"

namespace andp::sim {
namespace {

class MultitaskScene : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::textures_present())
      GTEST_SKIP() << "models/textures/sign_{sine,line,curve}.png not present yet";
  }
};

TEST_F(MultitaskScene, LoadsWithOffscreenBufferAndPanda) {
  Scene scene(test::model_path("multitask_scene.xml"));
  EXPECT_EQ(scene.model()->vis.global.offwidth, 640);
  EXPECT_EQ(scene.model()->vis.global.offheight, 480);
  EXPECT_NO_THROW(PandaIndices::find(scene));
  for (int i = 0; i < scene.model()->nlight; ++i) EXPECT_FALSE(scene.model()->light_castshadow[i]);
}

TEST_F(MultitaskScene, SetSignChangesTheMaterial) {
  Scene scene(test::model_path("multitask_scene.xml"));
  SignBoard board(scene);
  const int g = board.geom_id();
  for (int i : {0, 2, 1, 0}) {
    board.set_sign(i);
    EXPECT_EQ(scene.model()->geom_matid[g], board.material_id(i));
    EXPECT_EQ(board.sign(), i);
  }
  board.set_sign(Sign::kCurve);
  EXPECT_EQ(scene.model()->geom_matid[g], scene.material_id("sign_curve"));
  EXPECT_THROW(board.set_sign(3), std::out_of_range);
  EXPECT_THROW(board.set_sign(-1), std::out_of_range);
}

TEST_F(MultitaskScene, SignIsInFrontOfTheHandCameraAtTheStartPose) {
  Scene scene(test::model_path("multitask_scene.xml"));
  PandaSim sim(scene);
  const mjModel* m = scene.model();
  const mjData* d = scene.data();
  const int cam = scene.camera_id("hand_cam");
  const int g = scene.geom_id("sign");
  const Eigen::Vector3d c(d->cam_xpos + 3 * cam);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R(d->cam_xmat + 9 * cam);
  const double half_fovy = 0.5 * m->cam_fovy[cam] * kPi / 180;
  // Every corner of the sign's face projects inside the (square) image.
  const Eigen::Vector3d centre(d->geom_xpos + 3 * g);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> G(d->geom_xmat + 9 * g);
  EXPECT_GT(centre.x(), 3.0);
  EXPECT_NEAR(G(0, 2), -1.0, 1e-9);  // thin axis (local z) faces the robot (world -x)
  for (int sx : {-1, 1})
    for (int sy : {-1, 1}) {
      const Eigen::Vector3d corner =
          centre + G * Eigen::Vector3d(sx * m->geom_size[3 * g], sy * m->geom_size[3 * g + 1],
                                       -m->geom_size[3 * g + 2]);
      const Eigen::Vector3d local = R.transpose() * (corner - c);
      ASSERT_LT(local.z(), 0);  // in front (cameras look along -z)
      EXPECT_LT(std::abs(local.x() / -local.z()), std::tan(half_fovy));
      EXPECT_LT(std::abs(local.y() / -local.z()), std::tan(half_fovy));
    }
}

}  // namespace
}  // namespace andp::sim
