#pragma once
// The benchmark and test scenarios of the Trajectory Generator (issue: optimization core):
// (a) one arm moves above the blue cube avoiding the other cubes (4 collision constraints,
//     evaluated at the gripper points), (b) two arms move to the pan handles keeping their
//     distance (the paper's Cook Steak equality), (c) two arms carry the pan to the burner
//     keeping their distance, around a kettle and apart from each other (the Cook Steak and
//     Move Wet formulations of the offline planner: distance-keeping equality, collision-style
//     inequalities of both arms).

#include <random>
#include <string>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/formulation.hpp"

namespace narrate::scenarios {

inline void add_object(SceneState& s, const char* name, const Vec3& position, double size) {
  ObjectState o;
  o.name = name;
  o.position = position;
  o.size = size;
  s.objects.push_back(o);
}

/// Arms "left" at centre + across and "right" at centre - across, at rest there.
inline void add_two_arms(SceneState& s, const Vec3& centre, const Vec3& across) {
  ArmState left, right;
  left.name = "left";
  right.name = "right";
  left.position = centre + across;
  right.position = centre - across;
  left.x0 = left.position;
  right.x0 = right.position;
  s.arms = {left, right};
}

/// Four 0.04 m cubes; the arm starts low behind one of the other cubes, so the straight way to
/// the blue cube runs through it and the collision constraints must bend the path.
inline SceneState cubes(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.015, 0.015), behind(0.11, 0.15),
      height(0.025, 0.04);
  SceneState s;
  auto cube = [&](const char* name, double x, double y) {
    add_object(s, name, {x, y, 0.02}, 0.04);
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
  a.inequality_constraints = {"blue_cube.size - ca.norm_2(x - blue_cube.position)",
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
  add_two_arms(s, centre, Vec3(-half * std::sin(th), half * std::cos(th), 0.0));
  add_object(s, "pan", {0.55, 0.0, 0.03}, 0.24);
  add_object(s, "pan_handle_left", {0.55, half, 0.05}, 0.03);
  add_object(s, "pan_handle_right", {0.55, -half, 0.05}, 0.03);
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

/// Both grippers hold the pan's handles 0.32 m apart; the burner lies ahead in +x and a kettle
/// stands next to the left handle's straight way there, so the left arm must go around or over
/// it while the right arm keeps the distance.
inline SceneState carry_pan(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02), yaw(-0.3, 0.3);
  SceneState s;
  const double half = 0.16, th = yaw(rng);
  const Vec3 centre(0.32 + jitter(rng), jitter(rng), 0.12 + 0.5 * jitter(rng));
  add_two_arms(s, centre, Vec3(-half * std::sin(th), half * std::cos(th), 0.0));
  add_object(s, "pan", centre - Vec3(0, 0, 0.07), 0.24);
  add_object(s, "stove_burner", {0.62 + jitter(rng), jitter(rng), 0.01}, 0.2);
  add_object(s, "kettle", {0.47 + jitter(rng), 0.17 + jitter(rng), 0.1}, 0.08);
  return s;
}

inline dialect::OdAnswer carry_pan_to_burner_around_kettle() {
  dialect::OdAnswer a;
  a.objective =
      "ca.norm_2(x_left - (stove_burner.position + np.array([0, 0.16, 0.13])))**2 + "
      "ca.norm_2(x_right - (stove_burner.position + np.array([0, -0.16, 0.13])))**2";
  a.equality_constraints = {"ca.norm_2(x0_left - x0_right) - ca.norm_2(x_left - x_right)"};
  a.inequality_constraints = {"kettle.size - ca.norm_2(x_left - kettle.position)",
                              "kettle.size - ca.norm_2(x_right - kettle.position)",
                              "0.15 - ca.norm_2(x_left - x_right)"};
  return a;
}

}  // namespace narrate::scenarios
