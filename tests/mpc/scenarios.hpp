#pragma once
// The benchmark and test scenarios of the Trajectory Generator (issue: optimization core):
// (a) one arm moves above the blue cube avoiding the other cubes (4 collision constraints,
//     evaluated at the gripper points), (b) two arms move to the pan handles keeping their
//     distance (the paper's Cook Steak equality).

#include <random>
#include <string>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/formulation.hpp"

namespace narrate::scenarios {

/// Four 0.04 m cubes; the arm starts low behind one of the other cubes, so the straight way to
/// the blue cube runs through it and the collision constraints must bend the path.
inline SceneState cubes(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.015, 0.015), behind(0.11, 0.15),
      height(0.025, 0.04);
  SceneState s;
  auto cube = [&](const char* name, double x, double y) {
    ObjectState o;
    o.name = name;
    o.position = {x, y, 0.02};
    o.size = 0.04;
    s.objects.push_back(o);
  };
  cube("blue_cube", 0.50, 0.00);
  cube("red_cube", 0.42, 0.08);
  cube("green_cube", 0.56, -0.09);
  cube("orange_cube", 0.40, -0.07);
  const Vec3 blue = s.objects[0].position;
  const Vec3 obstacle = s.objects[1 + seed % 3].position;
  const Vec3 dir = (obstacle - blue).normalized();
  ArmState arm;
  arm.position = obstacle + dir * behind(rng) + Vec3(jitter(rng), jitter(rng), 0.0);
  arm.position.z() = height(rng);
  arm.x0 = arm.position;
  s.arms.push_back(arm);
  return s;
}

inline dialect::OdAnswer above_blue_avoiding_cubes() {
  dialect::OdAnswer a;
  a.objective = "ca.norm_2(x - (blue_cube.position + np.array([0, 0, blue_cube.size])))**2";
  a.inequality_constraints = {
      "blue_cube.size - ca.norm_2(x - blue_cube.position)",
      "1.5 * red_cube.size - ca.norm_2(x - red_cube.position)",
      "1.5 * green_cube.size - ca.norm_2(x - green_cube.position)",
      "1.5 * orange_cube.size - ca.norm_2(x - orange_cube.position)"};
  return a;
}

/// A pan with two handle objects 0.32 m apart; both arms start at that distance elsewhere.
inline SceneState pan(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dx(-0.15, 0.05), dz(0.12, 0.3), yaw(-0.4, 0.4);
  SceneState s;
  const double half = 0.16, th = yaw(rng);
  const Vec3 centre(0.5 + dx(rng), 0.05 * std::sin(3.0 * th), dz(rng));
  ArmState left, right;
  left.name = "left";
  right.name = "right";
  left.position = centre + Vec3(-half * std::sin(th), half * std::cos(th), 0.0);
  right.position = centre - Vec3(-half * std::sin(th), half * std::cos(th), 0.0);
  left.x0 = left.position;
  right.x0 = right.position;
  s.arms = {left, right};
  auto obj = [&](const char* name, Vec3 p, double size) {
    ObjectState o;
    o.name = name;
    o.position = p;
    o.size = size;
    s.objects.push_back(o);
  };
  obj("pan", {0.55, 0.0, 0.03}, 0.24);
  obj("pan_handle_left", {0.55, half, 0.05}, 0.03);
  obj("pan_handle_right", {0.55, -half, 0.05}, 0.03);
  return s;
}

inline dialect::OdAnswer both_grippers_to_handles_keeping_distance() {
  dialect::OdAnswer a;
  a.objective =
      "ca.norm_2(x_left - pan_handle_left.position)**2 + "
      "ca.norm_2(x_right - pan_handle_right.position)**2";
  a.equality_constraints = {"ca.norm_2(x0_left - x0_right) - ca.norm_2(x_left - x_right)"};
  return a;
}

}  // namespace narrate::scenarios
