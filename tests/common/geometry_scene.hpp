#pragma once
// A scene with every value a SceneState carries set, for the round-trip tests of its
// encodings (SCENE.json, the IDL samples, the scene description the prompts carry).

#include <cmath>

#include "narrate/core/scene.hpp"

namespace narrate::testing {

inline ObjectState geometry_object(const char* name, Vec3 position, double size, double psi) {
  ObjectState o;
  o.name = name;
  o.position = position;
  o.size = size;
  o.psi = psi;
  const double h = psi / 2;
  o.orientation = {0.0, 0.0, std::sin(h), std::cos(h)};
  return o;
}

/// Two arms (hands described) and the Move Wet objects with their geometry, off-grid values.
inline SceneState geometry_scene() {
  SceneState s;
  s.t = 12.345;
  for (const char* n : {"left", "right"}) {
    ArmState a;
    a.name = n;
    a.position = {0.4123, n[0] == 'l' ? 0.2871 : -0.3019, 0.1532};
    a.x0 = a.position + Vec3(0.01, -0.02, 0.03);
    a.psi = n[0] == 'l' ? 0.37 : -1.21;
    a.velocity = {0.05, -0.1, 0.02};
    a.gripper_width = 0.0612;
    a.hand = {Vec3(0.0, 0.0, -0.0719), Vec3(0.03, 0.1, 0.0265)};
    s.arms.push_back(a);
  }
  ObjectState pan = geometry_object("pan", {-0.0412, -0.3307, 0.0}, 0.24, 1.5708);
  pan.geometry.box = {Vec3(-0.063, 0.0, 0.0255), Vec3(0.183, 0.12, 0.0255)};
  pan.geometry.rim_height = 0.051;
  pan.geometry.floor_height = 0.006;
  pan.geometry.inner_radius = 0.114;
  pan.geometry.outer_radius = 0.12;
  ObjectState handle = geometry_object("pan_handle", {-0.0412, -0.1087, 0.03}, 0.022, -1.5708);
  handle.parent = "pan";
  ObjectState sponge = geometry_object("sponge", {-0.0488, 0.3213, 0.0175}, 0.09, 0.0711);
  sponge.geometry.box = {Vec3::Zero(), Vec3(0.045, 0.03, 0.017)};
  ObjectState sink = geometry_object("sink", {0.2, 0.0, 0.0}, 0.3, 0.0);
  sink.geometry.box = {Vec3(0.0, 0.0, -0.08), Vec3(0.15, 0.17, 0.08)};
  sink.geometry.basin = {Vec3(0.0, 0.0, -0.075), Vec3(0.14, 0.16, 0.075)};
  ObjectState burner = geometry_object("stove_burner", {0.2, 0.0, 0.035}, 0.18, 0.0);
  burner.parent = "sink";  // any other object will do
  burner.geometry.outer_radius = 0.09;
  s.objects = {pan, handle, sponge, sink, burner};
  return s;
}

}  // namespace narrate::testing
