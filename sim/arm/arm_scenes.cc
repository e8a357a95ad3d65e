#include "sim/arm/arm_scenes.h"

#include <algorithm>
#include <cmath>

#include "sim/ode.h"

namespace rewardc::sim::arm {
namespace {

constexpr int kMaxProbeContacts = 4;

// Places a bodiless geom at a world frame.
void SetGeomFrame(dGeomID geom, const Frame& f) {
  dGeomSetPosition(geom, f.p[0], f.p[1], f.p[2]);
  dMatrix3 r;
  ToOdeRotation(f.r.data(), r);
  dGeomSetRotation(geom, r);
}

bool Overlap(const dReal a[6], const std::array<double, 6>& b) {
  return a[0] <= b[1] && b[0] <= a[1] && a[2] <= b[3] && b[2] <= a[3] && a[4] <= b[5] &&
         b[4] <= a[5];
}

// Where a point of the tool that moved from `from` to `to` (3 each, m) in
// this step met the ball (centre (3), radius): the height of its entry into
// the sphere relative to the centre, in radii (1 at the top). A point that
// was inside already keeps the height of where it was; one that never
// entered gives -1.
double EntryHeight(const std::array<double, 3>& from, const std::array<double, 3>& to,
                   const dReal* centre, double radius) {
  double f[3], d[3];  // from - centre, to - from
  for (int k = 0; k < 3; ++k) {
    f[k] = from[k] - centre[k];
    d[k] = to[k] - from[k];
  }
  const double ff = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  if (ff <= radius * radius) return ff > 0.0 ? f[2] / std::sqrt(ff) : 1.0;
  // |f + t d| = radius: the first root in [0, 1]
  const double a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const double b = f[0] * d[0] + f[1] * d[1] + f[2] * d[2];
  const double disc = b * b - a * (ff - radius * radius);
  if (a <= 0.0 || disc < 0.0) return -1.0;
  const double t = (-b - std::sqrt(disc)) / a;
  if (t < 0.0 || t > 1.0) return -1.0;
  return (f[2] + t * d[2]) / radius;
}

Frame Offset(double x, double y, double z) {
  Frame f;
  f.p = {x, y, z};
  return f;
}

}  // namespace

Frame ToolMount(const ArmModel& model, const ArmTaskConfig& config) {
  if (config.scene == ArmScene::kTable) return Frame{};  // the gripper: the TCP itself
  ArmPose pose;
  ForwardKinematics(model, config.base_pos, config.start_q, &pose);
  Frame tool;  // level, world-aligned, at its nominal place
  tool.p = config.tool_nominal_pos;
  return pose.tcp.Inverse() * tool;
}

SceneGeoms::SceneGeoms(dWorldID world, const ArmModel& model, const ArmTaskConfig& config) {
  // the ground, z = 0
  colliders_.push_back(dCreatePlane(nullptr, 0, 0, 1, 0));
  touch_plane_ = dCreatePlane(nullptr, 0, 0, 1, kGroundTouchGap);

  if (config.scene == ArmScene::kTable) {
    const double top = config.table_top_z;
    const double floor = config.hole_floor_z;
    const Interval& tx = config.table_top_x;
    const Interval& ty = config.table_top_y;
    const Interval& hx = config.hole_x;
    const Interval& hy = config.hole_y;
    const double far = hx.hi + config.table_rim;
    AddStaticBox(tx.lo, tx.hi, ty.lo, ty.hi, 0.0, top);    // the top the ball lies on
    AddStaticBox(hx.lo, far, ty.lo, ty.hi, 0.0, floor);    // below the hole
    AddStaticBox(hx.hi, far, ty.lo, ty.hi, floor, top);    // the rim beyond the hole
    AddStaticBox(hx.lo, hx.hi, ty.lo, hy.lo, floor, top);  // beside the hole
    AddStaticBox(hx.lo, hx.hi, hy.hi, ty.hi, floor, top);
  }
  static_count_ = static_cast<int>(colliders_.size());
  static_top_ = 0.0;  // the ground's
  for (int s = 0; s < static_count_; ++s) {
    dReal aabb[6];
    dGeomGetAABB(colliders_[s], aabb);
    if (s == 0) aabb[5] = 0.0;  // the ground plane: nothing of it above z = 0
    static_aabbs_.push_back({aabb[0], aabb[1], aabb[2], aabb[3], aabb[4], aabb[5]});
    static_top_ = std::max(static_top_, static_cast<double>(aabb[5]));
  }

  tool_body_ = dBodyCreate(world);
  dBodySetKinematic(tool_body_);
  switch (config.scene) {
    case ArmScene::kBasket: {
      const double w = config.container_inner_half_width;
      const double t = config.container_wall_thickness;
      const double f = config.container_floor_thickness;
      const double h = config.container_wall_height;
      const double outer = 2.0 * (w + t);
      AddToolBox(outer, outer, f, 0.0, 0.0, -0.5 * f);  // the floor, its top at z = 0
      AddToolBox(t, outer, h, w + 0.5 * t, 0.0, 0.5 * h);
      AddToolBox(t, outer, h, -w - 0.5 * t, 0.0, 0.5 * h);
      AddToolBox(outer, t, h, 0.0, w + 0.5 * t, 0.5 * h);
      AddToolBox(outer, t, h, 0.0, -w - 0.5 * t, 0.5 * h);
      break;
    }
    case ArmScene::kPlate: {
      dGeomID plate = dCreateCylinder(nullptr, config.tray_radius, config.tray_thickness);
      dGeomSetBody(plate, tool_body_);
      dGeomSetOffsetPosition(plate, 0, 0, -0.5 * config.tray_thickness);  // top at z = 0
      colliders_.push_back(plate);
      Probe probe;
      probe.geom = dCreateCylinder(nullptr, config.tray_radius, config.tray_thickness);
      probe.local = Offset(0, 0, -0.5 * config.tray_thickness);
      probe.bound = std::hypot(config.tray_radius, 0.5 * config.tray_thickness);
      probe.tool = true;
      probes_.push_back(probe);
      break;
    }
    case ArmScene::kTable: {
      const GripperGeometry g;
      const double flange = -model.tcp_d;  // the flange's z in the TCP frame
      AddToolBox(g.hand_depth, g.hand_width, g.hand_length, 0.0, 0.0, flange + 0.5 * g.hand_length);
      const double finger_z = flange + g.finger_base + 0.5 * g.finger_length;
      const double finger_y = g.finger_opening + 0.5 * g.finger_width;
      AddToolBox(g.finger_depth, g.finger_width, g.finger_length, 0.0, finger_y, finger_z);
      AddToolBox(g.finger_depth, g.finger_width, g.finger_length, 0.0, -finger_y, finger_z);
      break;
    }
  }
  tool_geom_count_ = static_cast<int>(colliders_.size()) - static_count_;

  // the links: the forearm runs 0.384 m along frame 5's z up to its origin
  // (the wrist), the wrist 0.088 m along frame 6's x to frame 7, the last
  // link 0.107 m along frame 7's z to the flange
  const double forearm = model.dh_d[4];
  AddCapsule(kForearmRadius, forearm - 2.0 * kForearmRadius, 4, Offset(0, 0, -0.5 * forearm));
  Frame along_x = Offset(0.5 * model.dh_a[6], 0, 0);
  along_x.r = {0, 0, 1, 0, 1, 0, -1, 0, 0};  // Rot_y(90 degrees): the capsule's z along x
  AddCapsule(kWristRadius, model.dh_a[6], 5, along_x);
  AddCapsule(kFlangeRadius, model.flange_d, 6, Offset(0, 0, 0.5 * model.flange_d));
}

SceneGeoms::~SceneGeoms() {
  // geoms are not owned by the world (its bodies are)
  for (dGeomID g : colliders_) dGeomDestroy(g);
  for (const Probe& p : probes_) dGeomDestroy(p.geom);
  dGeomDestroy(touch_plane_);
}

void SceneGeoms::AddCapsule(double radius, double length, int parent, const Frame& local) {
  Probe probe;
  probe.geom = dCreateCapsule(nullptr, radius, std::max(length, 0.0));
  probe.parent = parent;
  probe.local = local;
  probe.bound = 0.5 * std::max(length, 0.0) + radius;
  probes_.push_back(probe);
}

bool SceneGeoms::Supported(dGeomID ball) const {
  dContactGeom found[kMaxProbeContacts];
  dReal aabb[6];
  dGeomGetAABB(ball, aabb);
  for (int s = 0; s < static_count_; ++s) {
    if (!Overlap(aabb, static_aabbs_[s])) continue;
    if (dCollide(ball, colliders_[s], kMaxProbeContacts, found, sizeof(dContactGeom)) > 0) {
      return true;
    }
  }
  return false;
}

bool SceneGeoms::TouchesGround(const ArmPose& pose, const Frame& tool) const {
  dContactGeom found[kMaxProbeContacts];
  for (const Probe& probe : probes_) {
    const Frame at = probe.At(pose, tool);
    if (at.p[2] - probe.bound >= kGroundTouchGap) continue;  // wholly above it
    SetGeomFrame(probe.geom, at);
    if (dCollide(probe.geom, touch_plane_, kMaxProbeContacts, found, sizeof(dContactGeom)) > 0) {
      return true;
    }
  }
  return false;
}

double SceneGeoms::Penetration(const ArmPose& pose, const Frame& tool, dGeomID ball,
                               const Frame* tool_from) const {
  dContactGeom found[kMaxProbeContacts];
  double deepest = 0.0;
  const dReal* centre = ball != nullptr ? dGeomGetPosition(ball) : nullptr;
  const double radius = ball != nullptr ? dGeomSphereGetRadius(ball) : 0.0;
  int supported = -1;  // whether the ball rests on a static geom; found when needed
  for (const Probe& probe : probes_) {
    const Frame at = probe.At(pose, tool);
    // a probe wholly above every static geom, and away from the ball,
    // touches nothing: no ODE call
    const bool near_static = at.p[2] - probe.bound < static_top_;
    bool near_ball = false;
    if (centre != nullptr && probe.tool) {
      const double dx = at.p[0] - centre[0], dy = at.p[1] - centre[1], dz = at.p[2] - centre[2];
      const double reach = probe.bound + radius;
      near_ball = dx * dx + dy * dy + dz * dz < reach * reach;
    }
    if (!near_static && !near_ball) continue;
    SetGeomFrame(probe.geom, at);
    dReal aabb[6];
    dGeomGetAABB(probe.geom, aabb);
    for (int s = 0; near_static && s < static_count_; ++s) {
      if (!Overlap(aabb, static_aabbs_[s])) continue;
      const int n =
          dCollide(probe.geom, colliders_[s], kMaxProbeContacts, found, sizeof(dContactGeom));
      for (int c = 0; c < n; ++c) deepest = std::max(deepest, static_cast<double>(found[c].depth));
    }
    if (!near_ball) continue;
    const int n = dCollide(probe.geom, ball, kMaxProbeContacts, found, sizeof(dContactGeom));
    const Frame back = tool_from != nullptr ? (*tool_from * probe.local) * at.Inverse() : Frame{};
    for (int c = 0; c < n; ++c) {
      if (found[c].depth <= deepest) continue;
      // where on the ball the tool touches: on its upper cap, it presses
      // the ball into what it rests on (if it rests on anything)
      const std::array<double, 3> p = {found[c].pos[0], found[c].pos[1], found[c].pos[2]};
      double up = (p[2] - centre[2]) / radius;
      if (tool_from != nullptr) up = std::max(up, EntryHeight(back.Apply(p), p, centre, radius));
      if (up <= kPinchCosine) continue;
      if (supported < 0) supported = Supported(ball) ? 1 : 0;
      if (supported == 1) deepest = found[c].depth;
    }
  }
  return deepest;
}

dGeomID SceneGeoms::AddStaticBox(double x0, double x1, double y0, double y1, double z0, double z1) {
  dGeomID box = dCreateBox(nullptr, x1 - x0, y1 - y0, z1 - z0);
  dGeomSetPosition(box, 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1));
  colliders_.push_back(box);
  return box;
}

dGeomID SceneGeoms::AddToolBox(double sx, double sy, double sz, double cx, double cy, double cz) {
  dGeomID box = dCreateBox(nullptr, sx, sy, sz);
  dGeomSetBody(box, tool_body_);
  dGeomSetOffsetPosition(box, cx, cy, cz);
  colliders_.push_back(box);
  Probe probe;  // its copy for the arm's tests
  probe.geom = dCreateBox(nullptr, sx, sy, sz);
  probe.local = Offset(cx, cy, cz);
  probe.bound = 0.5 * std::sqrt(sx * sx + sy * sy + sz * sz);
  probe.tool = true;
  probes_.push_back(probe);
  return box;
}

}  // namespace rewardc::sim::arm
