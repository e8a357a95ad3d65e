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
// The ball collides with these geoms, dynamically (ODE contacts). The arm
// is kept out of the table and the ground kinematically: a second set of
// geoms, the arm's probes (copies of the tool's geoms and capsules around the
// forearm and the wrist), is placed at a candidate pose and tested against
// the static geoms (Penetration); the env does not move the arm deeper into
// them (sim/arm/arm_env.h, "Blocking"). TouchesGround tests the same probes
// against the ground, for the termination of a task that ends when the arm
// touches it. docs/fidelity-arm.md says why.
#pragma once

#include <ode/ode.h>

#include <array>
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

// Capsules around the links that can reach the table or the ground [EST:
// the Panda's forearm and wrist castings are about 0.11 to 0.12 m across,
// the flange about 0.09 m; FE data sheet drawings]. Each runs along a
// segment fixed in a link frame (sim/arm/arm.h, modified DH).
inline constexpr double kForearmRadius = 0.06;  // m, link 4 to the wrist (frame 5's -z, 0.384 m)
inline constexpr double kWristRadius = 0.055;   // m, frame 6 to frame 7 (frame 6's x, 0.088 m)
inline constexpr double kFlangeRadius = 0.045;  // m, frame 7 to the flange (frame 7's z, 0.107 m)

// A squeezed ball. The ball blocks the tool's motion (as the table does)
// where the tool touches it on its upper cap, within this angle of straight
// down, while the ball rests on a static geom: a push there drives the ball
// into its support, a contact set with no rigid solution (docs/fidelity-arm.md,
// "Blocking"). 45 degrees: with friction 1 a steeper push wedges the ball
// (its friction cone holds it), a shallower one rolls it away.
inline constexpr double kPinchCosine = 0.7071;  // cos 45 degrees

// The arm touches the ground where a probe comes within this height of it
// [EST: more than blocking's gap, so that an arm the ground stopped counts
// as touching: the bisection leaves at most 1/16 of a substep's travel,
// about 0.4 mm for the basket and the tray at 2.5 m/s].
inline constexpr double kGroundTouchGap = 0.002;  // m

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

  // The deepest penetration (m, 0 when none) of the arm's probes, placed at
  // `pose` with the tool at `tool`, into the static geoms (the ground, the
  // table), and, if `ball` is given and the ball rests on a static geom, of
  // the tool's probes into the ball on its upper cap (kPinchCosine). Pairs
  // whose bounding boxes do not overlap are skipped. With `tool_from`, the
  // tool's frame before this step, a contact counts as on the upper cap also
  // where the tool's point entered the ball there on its way from tool_from:
  // a hand coming down fast (1.5 m/s is 12 mm per 120 Hz step) is already
  // past the cap's edge at the new pose, and ODE then squeezed the ball out at
  // up to 4.5 times the hand's speed (docs/fidelity-arm.md, "Blocking").
  double Penetration(const ArmPose& pose, const Frame& tool, dGeomID ball = nullptr,
                     const Frame* tool_from = nullptr) const;
  // Whether the ball geom touches a static geom.
  bool Supported(dGeomID ball) const;
  // Whether a probe, placed at `pose` with the tool at `tool`, reaches
  // below z = kGroundTouchGap.
  bool TouchesGround(const ArmPose& pose, const Frame& tool) const;

 private:
  // A geom of the arm placed at frames[parent] * local; parent kToolParent
  // is the tool frame, 0..6 the link frames.
  static constexpr int kToolParent = -1;
  struct Probe {
    dGeomID geom = nullptr;
    int parent = kToolParent;
    Frame local;
    double bound = 0.0;  // m, the radius of a sphere about local.p enclosing the geom
    bool tool = false;   // a copy of a tool geom (tested against the ball)
    // where the probe is with the arm at `pose` and the tool at `tool`
    Frame At(const ArmPose& pose, const Frame& tool) const {
      return (parent == kToolParent ? tool : pose.joint[parent]) * local;
    }
  };
  void AddCapsule(double radius, double length, int parent, const Frame& local);

  dGeomID AddStaticBox(double x0, double x1, double y0, double y1, double z0, double z1);
  // A box on the tool body, centred at (cx, cy, cz) in the tool frame.
  dGeomID AddToolBox(double sx, double sy, double sz, double cx, double cy, double cz);

  dBodyID tool_body_ = nullptr;
  dGeomID touch_plane_ = nullptr;  // z = kGroundTouchGap, in no contact
  std::vector<dGeomID> colliders_;
  int tool_geom_count_ = 0;
  int static_count_ = 0;
  double static_top_ = 0.0;                          // m, the highest point of any static geom
  std::vector<std::array<double, 6>> static_aabbs_;  // (static_count_) ODE order: x0 x1 y0 y1 z0 z1
  std::vector<Probe> probes_;
};

}  // namespace rewardc::sim::arm
