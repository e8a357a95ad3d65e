#include "sim/arm/arm_scenes.h"

namespace rewardc::sim::arm {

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
  const int static_count = static_cast<int>(colliders_.size());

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
  tool_geom_count_ = static_cast<int>(colliders_.size()) - static_count;
}

SceneGeoms::~SceneGeoms() {
  // geoms are not owned by the world (its bodies are)
  for (dGeomID g : colliders_) dGeomDestroy(g);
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
  return box;
}

}  // namespace rewardc::sim::arm
