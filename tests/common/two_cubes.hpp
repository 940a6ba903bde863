#pragma once
// A scene the language tests share: one arm above a red and a blue cube on the table.

#include "narrate/core/scene.hpp"

namespace narrate::testing {

inline SceneState two_cubes() {
  SceneState s;
  ArmState a;
  a.position = {0.3, 0.0, 0.3};
  s.arms.push_back(a);
  ObjectState red;
  red.name = "red_cube";
  red.position = {0.42, 0.08, 0.02};
  red.size = 0.04;
  ObjectState blue = red;
  blue.name = "blue_cube";
  blue.position = {0.5, 0.0, 0.02};
  s.objects = {red, blue};
  return s;
}

}  // namespace narrate::testing
