// markers_node: chassis_state in, a visualization_msgs/MarkerArray on `markers` out (one
// namespace per element, stable ids, frame_locked), drawn by odd::viz::chassisShapes. It needs
// only recorded topics, so the same markers come live and from a bag. With ~odom_tf it also
// turns `odom` into the odom -> base_link transform (replay.launch: a bag needs no /tf).
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <cmath>
#include <cstdio>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include "offset_diff_drive/ChassisState.h"
#include "offset_diff_drive/drive/axis_limiter.h"
#include "offset_diff_drive/link/bridge.h"
#include "offset_diff_drive/markers.h"
#include "offset_diff_drive/settings/other_nodes.h"
#include "ros_params.h"

namespace {

visualization_msgs::Marker toMarker(const odd::viz::Shape& s, const ros::Time& stamp) {
  using visualization_msgs::Marker;
  Marker m;
  m.header.stamp = stamp;
  m.header.frame_id = s.frame;
  m.ns = s.ns;
  m.id = s.id;
  m.action = Marker::ADD;
  m.frame_locked = true;
  m.pose.orientation.w = 1.0;
  m.color.r = s.colour.r;
  m.color.g = s.colour.g;
  m.color.b = s.colour.b;
  m.color.a = s.colour.a;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  switch (s.kind) {
    case odd::viz::Shape::Kind::kTriangles:
      m.type = Marker::TRIANGLE_LIST;
      break;
    case odd::viz::Shape::Kind::kLines:
      m.type = Marker::LINE_LIST;
      m.scale.x = s.width;
      break;
    case odd::viz::Shape::Kind::kArrow:
      m.type = Marker::ARROW;
      m.scale.x = s.width;          // shaft diameter
      m.scale.y = 2.0 * s.width;    // head diameter
      m.scale.z = 2.5 * s.width;    // head length
      break;
    case odd::viz::Shape::Kind::kSpheres:
      m.type = Marker::SPHERE_LIST;
      m.scale.x = m.scale.y = m.scale.z = s.width;
      break;
    case odd::viz::Shape::Kind::kText:
      m.type = Marker::TEXT_VIEW_FACING;
      m.scale.z = s.width;  // the height of a capital
      m.text = s.text;
      if (!s.points.empty()) {
        m.pose.position.x = s.points[0].x;
        m.pose.position.y = s.points[0].y;
        m.pose.position.z = s.points[0].z;
      }
      return m;
  }
  for (const odd::viz::Point& p : s.points) {
    geometry_msgs::Point g;
    g.x = p.x;
    g.y = p.y;
    g.z = p.z;
    m.points.push_back(g);
  }
  // A zero-length arrow is invalid for RViz: draw it as a dot.
  if (m.type == Marker::ARROW && m.points.size() == 2 && m.points[0].x == m.points[1].x &&
      m.points[0].y == m.points[1].y) {
    m.points[1].x += 1e-4;
  }
  return m;
}

class MarkersNode {
 public:
  MarkersNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : s_(odd::nodes::loadParameters(pnh, odd::settings::markersNodeSchema())),
        robot_(odd::nodes::robotParams(s_.drive.params_file)),
        region_(odd::compensationRegion(s_.drive.compensation_bands,
                                        "markers_node: 'compensation_bands'")) {
    base_frame_ = s_.drive.base_frame;
    odom_frame_ = s_.drive.odom_frame;
    settings_ = s_.markers;
    pub_ = nh.advertise<visualization_msgs::MarkerArray>("markers", 10);
    sub_ = nh.subscribe("chassis_state", 10, &MarkersNode::onState, this);
    if (s_.odom_tf) {
      odom_sub_ = nh.subscribe("odom", 10, &MarkersNode::onOdom, this);
    }
  }

 private:
  void onState(const offset_diff_drive::ChassisState::ConstPtr& m) {
    odd::viz::ChassisView v;
    v.chassis_yaw = m->chassis_yaw;
    v.beta = m->beta;
    v.gamma_in = m->gamma_in;
    v.gamma_out = m->gamma_out;
    v.gamma_goal = m->gamma_goal;
    v.gamma_measured = m->gamma_measured;
    v.speed_in = std::hypot(m->input.linear.x, m->input.linear.y);
    v.speed_out = m->speed;
    v.speed_measured = m->speed_measured;
    v.compensation_enabled =
        m->compensation != offset_diff_drive::ChassisState::COMPENSATION_DISABLED;
    v.region_measured = static_cast<odd::Region>(m->region_measured);
    v.gamma_err = m->gamma_err;
    if (m->compensation <= offset_diff_drive::ChassisState::COMPENSATION_OUTSIDE_REGION) {
      v.compensation = static_cast<odd::CompensationStatus>(m->compensation);
    }
    v.limit = m->limit < odd::drive::kBoundCount
                  ? odd::drive::toString(static_cast<odd::drive::Bound>(m->limit))
                  : "?";
    v.bridge = m->bridge_state == offset_diff_drive::ChassisState::BRIDGE_NO_STATUS
                   ? ""
                   : odd::link::toString(static_cast<odd::link::BridgeState>(m->bridge_state));
    v.enabled = m->enabled;
    v.zmp_known = std::isfinite(m->tipover_margin_dynamic);
    v.zmp = odd::Vec2(m->zmp.x, m->zmp.y);
    v.margin_dynamic = m->tipover_margin_dynamic;
    // The payload the drive assumes (~set_payload), so that the centre of mass and the support's
    // colour follow it, live and from a bag; one the parameter set's checks refuse is not drawn.
    if (m->payload_mass != robot_.payload_mass || m->payload.x != robot_.payload_x ||
        m->payload.y != robot_.payload_y || m->payload.z != robot_.h_payload) {
      odd::RobotParams p = robot_;
      p.payload_mass = m->payload_mass;
      p.payload_x = m->payload.x;
      p.payload_y = m->payload.y;
      p.h_payload = m->payload.z;
      try {
        p.validate();
        robot_ = p;
      } catch (const odd::config::Error& e) {
        ROS_WARN_THROTTLE(10.0, "markers_node: chassis_state's payload ignored: %s", e.what());
      }
    }
    visualization_msgs::MarkerArray out;
    for (const odd::viz::Shape& shape : odd::viz::chassisShapes(robot_, region_, v, settings_)) {
      out.markers.push_back(toMarker(shape, m->header.stamp));
      if (shape.frame == "base_link") out.markers.back().header.frame_id = base_frame_;
    }
    pub_.publish(out);
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = m->header.stamp;
    tf.header.frame_id = odom_frame_;
    tf.child_frame_id = base_frame_;
    tf.transform.translation.x = m->pose.pose.position.x;
    tf.transform.translation.y = m->pose.pose.position.y;
    tf.transform.translation.z = m->pose.pose.position.z;
    tf.transform.rotation = m->pose.pose.orientation;
    tf_.sendTransform(tf);
  }

  odd::settings::MarkersNode s_;
  odd::RobotParams robot_;
  odd::CompensationRegion region_;
  odd::viz::MarkerSettings settings_;
  std::string base_frame_, odom_frame_;
  ros::Publisher pub_;
  ros::Subscriber sub_, odom_sub_;
  tf2_ros::TransformBroadcaster tf_;
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  ros::init(argc, argv, "markers_node");
  ros::NodeHandle nh, pnh("~");
  int code = 0;
  const auto node = odd::nodes::makeNode<MarkersNode>("markers_node", nh, pnh, &code);
  if (!node) return code;
  ros::spin();
  return 0;
}
