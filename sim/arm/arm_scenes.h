// The arm's three scenes in ODE: what the ball can touch.
//
// Consumes: an ArmTaskConfig (the scene and its dimensions) and an ODE world.
// Produces: the collision geometry of one env: the ground, the table (kTable)
// as static boxes, and the tool as an ODE kinematic body carrying its boxes
// or cylinder: the basket (a floor and four walls), the tray (a flat
// cylinder) or, for pushing, the gripper (the hand and two fingers).
//
// The tool frame. The basket's frame has its origin at the centre of the
// inner floor, the tray's at the centre of its top surface, both with z up
// in the start pose; the gripper's frame is the TCP frame (sim/arm/arm.h).
// The tool is rigidly mounted on the TCP: ToolMount gives the fixed
// transform, found by placing the tool level at tool_nominal_pos with the arm
// in its (noise-free) start pose.
//
// Only the ball collides, and only with these geoms: the arm's links are not
// colliders, and the tool does not collide with the table or the ground.
// docs/fidelity-arm.md says why this is enough for the three tasks.
#pragma once

#include <ode/ode.h>

#include <vector>

#include "sim/arm/arm.h"

namespace rewardc::sim::arm {

// The gripper's collision boxes in the TCP frame [EST: the Panda hand's
// outline, FE data sheet: 0.204 m wide across the fingers, about 0.063 m
// deep, its body 0.066 m long from the flange; fingers about 0.02 m square
// and 0.054 m long, their inner faces finger_opening m from the centre].
struct GripperGeometry {
  double hand_width = 0.204;      // m, along the TCP y axis
  double hand_depth = 0.063;      // m, along the TCP x axis
  double hand_length = 0.066;     // m, along the TCP z axis, from the flange
  double finger_width = 0.02;     // m, along y
  double finger_depth = 0.02;     // m, along x
  double finger_length = 0.054;   // m, along z, ending 0.0086 m beyond the TCP
  double finger_opening = 0.015;  // m, each finger's inner face from the centre [UP: 0.015]
  double finger_base = 0.0584;    // m, finger joints beyond the flange [FE]
};

// The tool's frame relative to the TCP.
Frame ToolMount(const ArmModel& model, const ArmTaskConfig& config);

// The collision geometry of one env. Geoms belong to no space: the env tests
// the ball against each directly (dCollide).
class SceneGeoms {
 public:
  SceneGeoms(dWorldID world, const ArmModel& model, const ArmTaskConfig& config);
  ~SceneGeoms();
  SceneGeoms(const SceneGeoms&) = delete;
  SceneGeoms& operator=(const SceneGeoms&) = delete;

  dBodyID tool_body() const { return tool_body_; }  // kinematic
  // Everything the ball can touch: the static geoms, then the tool's.
  const std::vector<dGeomID>& colliders() const { return colliders_; }
  // How many of colliders() are the tool's (the last ones).
  int tool_geom_count() const { return tool_geom_count_; }

 private:
  dGeomID AddStaticBox(double x0, double x1, double y0, double y1, double z0, double z1);
  // A box on the tool body, centred at (cx, cy, cz) in the tool frame.
  dGeomID AddToolBox(double sx, double sy, double sz, double cx, double cy, double cz);

  dBodyID tool_body_ = nullptr;
  std::vector<dGeomID> colliders_;
  int tool_geom_count_ = 0;
};

}  // namespace rewardc::sim::arm
