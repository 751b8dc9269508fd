#include "orchard_mapping/octomap_server.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <octomap/AbstractOcTree.h>
#include <orchard_msgs/Octomap.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/exceptions.h>
#include <visualization_msgs/MarkerArray.h>

#include <orchard_plumbing/cloud_check.h>
#include <orchard_plumbing/octree_io.h>
#include <orchard_plumbing/params.h>

#include "orchard_mapping/cloud_conversion.h"

namespace orchard_mapping
{
namespace
{
std::string prob(const char* name, double v, double lo, double hi)
{
  if (std::isfinite(v) && v > lo && v < hi)
    return "";
  std::ostringstream s;
  s << name << " = " << v << " is outside (" << lo << ", " << hi << ")";
  return s.str();
}
}  // namespace

std::string OctomapServerConfig::validate() const
{
  if (frame_id.empty())
    return "frame_id is empty";
  if (!(std::isfinite(resolution) && resolution >= 0.001 && resolution <= 10.0))
  {
    std::ostringstream s;
    s << "resolution = " << resolution << " m is outside [0.001, 10]";
    return s.str();
  }
  if (!std::isfinite(max_range))
    return "sensor_model/max_range is not finite (<= 0 = unlimited)";
  std::string e;
  if (!(e = prob("sensor_model/hit", prob_hit, 0.5, 1.0)).empty())
    return e;
  if (!(e = prob("sensor_model/miss", prob_miss, 0.0, 0.5)).empty())
    return e;
  if (!(e = prob("sensor_model/min", thres_min, 0.0, 1.0)).empty())
    return e;
  if (!(e = prob("sensor_model/max", thres_max, thres_min, 1.0)).empty())
    return e;
  if (!(pointcloud_min_z < pointcloud_max_z))
    return "pointcloud_min_z must be below pointcloud_max_z";
  if (!(occupancy_min_z < occupancy_max_z))
    return "occupancy_min_z must be below occupancy_max_z";
  if (!(std::isfinite(color_factor) && color_factor >= 0.0 && color_factor <= 1.0))
    return "color_factor is outside [0, 1]";
  if (!(std::isfinite(publish_period) && publish_period >= 0.0))
    return "publish_period must be >= 0 s (0 = after every cloud)";
  if (!(std::isfinite(tf_timeout) && tf_timeout >= 0.0 && tf_timeout <= 10.0))
    return "tf_timeout is outside [0, 10] s";
  if (queue_size < 1 || queue_size > 1000)
    return "queue_size is outside [1, 1000]";
  return "";
}

OctomapServerConfig readOctomapServerConfig(const ros::NodeHandle& private_nh)
{
  OctomapServerConfig c;
  const orchard_plumbing::ParamReader in(private_nh);
  in.read("frame_id", &c.frame_id);
  in.read("resolution", &c.resolution);
  const orchard_plumbing::ParamReader sensor = in.scope("sensor_model");
  sensor.read("max_range", &c.max_range);
  sensor.read("hit", &c.prob_hit);
  sensor.read("miss", &c.prob_miss);
  sensor.read("min", &c.thres_min);
  sensor.read("max", &c.thres_max);
  in.read("pointcloud_min_z", &c.pointcloud_min_z);
  in.read("pointcloud_max_z", &c.pointcloud_max_z);
  in.read("occupancy_min_z", &c.occupancy_min_z);
  in.read("occupancy_max_z", &c.occupancy_max_z);
  in.read("filter_speckles", &c.filter_speckles);
  in.read("latch", &c.latch);
  in.read("centers_at_resolution", &c.centers_at_resolution);
  in.read("color_factor", &c.color_factor);
  in.read("publish_period", &c.publish_period);
  in.read("tf_timeout", &c.tf_timeout);
  in.read("queue_size", &c.queue_size);
  in.read("map_file", &c.map_file);
  in.refuseUnknown();
  return c;
}

namespace
{
OctomapServerConfig readConfigOrExit(const ros::NodeHandle& private_nh)
{
  try
  {
    return readOctomapServerConfig(private_nh);
  }
  catch (const orchard_plumbing::ParamError& e)
  {
    ROS_FATAL("[orchard_mapping::OctomapServer] bad parameter %s/%s", private_nh.getNamespace().c_str(), e.what());
    throw std::invalid_argument(e.what());
  }
}
}  // namespace

OctomapServer::OctomapServer(ros::NodeHandle nh, ros::NodeHandle private_nh)
  : nh_(nh), pnh_(private_nh), config_(readConfigOrExit(private_nh)), tf_listener_(tf_buffer_)
{
  const std::string error = config_.validate();
  if (!error.empty())
  {
    ROS_FATAL("[orchard_mapping::OctomapServer] bad parameter: %s", error.c_str());
    throw std::invalid_argument(error);
  }
  tree_.reset(new octomap::OcTree(config_.resolution));
  applySensorModel();
  InsertionConfig ic;
  ic.max_range = config_.max_range;
  inserter_ = ScanInserter(ic);
  cloud_filter_.min_z = config_.pointcloud_min_z;
  cloud_filter_.max_z = config_.pointcloud_max_z;
  if (!config_.map_file.empty())
  {
    std::string why;
    if (!loadMap(config_.map_file, &why))
    {
      ROS_FATAL("[orchard_mapping::OctomapServer] cannot load map_file %s", why.c_str());
      throw std::runtime_error(why);
    }
  }

  binary_pub_ = advertiseProduct<orchard_msgs::Octomap>("octomap_binary", MapProduct::kBinary);
  centers_pub_ = advertiseProduct<sensor_msgs::PointCloud2>("octomap_point_cloud_centers", MapProduct::kCenters);
  markers_pub_ = advertiseProduct<visualization_msgs::MarkerArray>("occupied_cells_vis_array", MapProduct::kMarkers);
  projected_pub_ = advertiseProduct<nav_msgs::OccupancyGrid>("projected_map", MapProduct::kProjected);
  cloud_sub_ = nh_.subscribe("cloud_in", config_.queue_size, &OctomapServer::cloudCallback, this);
  save_srv_ = pnh_.advertiseService("save_map", &OctomapServer::saveMap, this);
  reset_srv_ = pnh_.advertiseService("reset", &OctomapServer::resetMap, this);
  clear_srv_ = pnh_.advertiseService("clear_bbx", &OctomapServer::clearBbx, this);
  if (config_.publish_period > 0.0)
    publish_timer_ = nh_.createTimer(ros::Duration(config_.publish_period), &OctomapServer::publishTimer, this);
  tally_.start(ros::WallTime::now().toSec());

  ROS_INFO("[orchard_mapping::OctomapServer] frame_id %s, resolution %.3f m, max_range %.2f m, hit %.2f, miss "
           "%.2f, clamping [%.2f, %.2f], pointcloud z [%g, %g], occupancy z [%g, %g], filter_speckles %d, latch "
           "%d, publish_period %.2f s, cloud_in = %s%s%s",
           config_.frame_id.c_str(), config_.resolution, config_.max_range, config_.prob_hit, config_.prob_miss,
           config_.thres_min, config_.thres_max, config_.pointcloud_min_z, config_.pointcloud_max_z,
           config_.occupancy_min_z, config_.occupancy_max_z, config_.filter_speckles, config_.latch,
           config_.publish_period, cloud_sub_.getTopic().c_str(), config_.map_file.empty() ? "" : ", map_file ",
           config_.map_file.c_str());
  if (tree_->size() > 0)
    publishAll(ros::Time::now());
}

void OctomapServer::applySensorModel()
{
  tree_->setProbHit(config_.prob_hit);
  tree_->setProbMiss(config_.prob_miss);
  tree_->setClampingThresMin(config_.thres_min);
  tree_->setClampingThresMax(config_.thres_max);
}

bool OctomapServer::loadMap(const std::string& filename, std::string* error)
{
  orchard_plumbing::OctreeStreamInfo info;
  std::unique_ptr<octomap::OcTree> loaded = orchard_plumbing::loadMapFile(filename, error, &info);
  if (!loaded)
    return false;
  // The map's products expand pruned occupied leaves into voxel centres: refuse a map whose
  // leaves stand for more than they may hold, before anything is built from it.
  if (info.occupied_voxels > CenterOptions::kMaxCenters)
  {
    *error = "'" + filename + "': its occupied leaves stand for " + std::to_string(info.occupied_voxels) + " voxels (at most " +
             std::to_string(CenterOptions::kMaxCenters) + ")";
    return false;
  }
  if (std::fabs(loaded->getResolution() - config_.resolution) > 1e-9)
    ROS_WARN("[orchard_mapping::OctomapServer] map_file resolution %.3f m replaces the parameter's %.3f m",
             loaded->getResolution(), config_.resolution);
  config_.resolution = loaded->getResolution();
  tree_ = std::move(loaded);
  applySensorModel();
  map_changed_ = true;
  ROS_INFO("[orchard_mapping::OctomapServer] loaded %s: %zu nodes at %.3f m", filename.c_str(), tree_->size(),
           tree_->getResolution());
  return true;
}

void OctomapServer::cloudCallback(const sensor_msgs::PointCloud2::ConstPtr& cloud)
{
  const ros::WallTime start = ros::WallTime::now();
  RigidTransform T_map_sensor;
  if (!sensorPose(*cloud, &T_map_sensor))
    return;
  std::string why = orchard_plumbing::checkCloud(*cloud);
  std::size_t kept = 0;
  if (why.empty())
  {
    std::lock_guard<std::mutex> lock(mutex_);
    why = insertCloud(*cloud, T_map_sensor, cloud_filter_, &inserter_, tree_.get(), &xyz_, &kept);
    map_changed_ = true;
  }
  const CloudOutcome outcome = insertionOutcome(why);
  if (outcome != CloudOutcome::kInserted)
  {
    reportSkipped(*cloud, outcome, why);
    return;
  }
  const double seconds = (ros::WallTime::now() - start).toSec();
  const double now = ros::WallTime::now().toSec();
  if (tally_.inserted(kept, seconds, now))
    ROS_INFO("[orchard_mapping::OctomapServer] %s", tally_.takeSummary(now, tree_->size()).c_str());
  if (config_.publish_period <= 0.0)
    publishAll(cloud->header.stamp);
}

bool OctomapServer::sensorPose(const sensor_msgs::PointCloud2& cloud, RigidTransform* T_map_sensor)
{
  geometry_msgs::TransformStamped T;
  try
  {
    T = tf_buffer_.lookupTransform(config_.frame_id, cloud.header.frame_id, cloud.header.stamp,
                                   ros::Duration(config_.tf_timeout));
  }
  catch (const tf2::LookupException& e)
  {
    const std::size_t dropped = tally_.dropped(CloudOutcome::kNoTransform);
    ROS_WARN_THROTTLE(5.0, "[orchard_mapping::OctomapServer::cloudCallback] cloud dropped, no transform %s <- %s: "
                           "%s (%zu dropped so far)", config_.frame_id.c_str(), cloud.header.frame_id.c_str(),
                      e.what(), dropped);
    return false;
  }
  catch (const tf2::ExtrapolationException& e)
  {
    const std::size_t dropped = tally_.dropped(CloudOutcome::kNoTransform);
    ROS_WARN_THROTTLE(5.0, "[orchard_mapping::OctomapServer::cloudCallback] cloud dropped, transform not available "
                           "at the cloud's stamp: %s (%zu dropped so far)", e.what(), dropped);
    return false;
  }
  catch (const tf2::TransformException& e)  // connectivity, timeout, invalid argument
  {
    const std::size_t dropped = tally_.dropped(CloudOutcome::kNoTransform);
    ROS_WARN_THROTTLE(5.0, "[orchard_mapping::OctomapServer::cloudCallback] cloud dropped, tf: %s (%zu dropped so "
                           "far)", e.what(), dropped);
    return false;
  }
  std::string bad_rotation;
  if (!toRigidTransform(T.transform, T_map_sensor, &bad_rotation))
  {
    const std::size_t dropped = tally_.dropped(CloudOutcome::kNoTransform);
    ROS_WARN_THROTTLE(5.0, "[orchard_mapping::OctomapServer::cloudCallback] cloud dropped, transform %s <- %s: %s "
                           "(%zu dropped so far)", config_.frame_id.c_str(), cloud.header.frame_id.c_str(),
                      bad_rotation.c_str(), dropped);
    return false;
  }
  return true;
}

void OctomapServer::reportSkipped(const sensor_msgs::PointCloud2& cloud, CloudOutcome outcome, const std::string& why)
{
  const std::size_t skipped = tally_.dropped(outcome);
  if (outcome == CloudOutcome::kWithoutPoints)
  {
    // Well formed but nothing within the camera's range (NaN = no depth): nothing to insert.
    ROS_WARN_THROTTLE(30.0, "[orchard_mapping::OctomapServer::cloudCallback] cloud skipped (frame '%s', stamp "
                            "%.3f): %s (%zu such clouds so far)", cloud.header.frame_id.c_str(),
                      cloud.header.stamp.toSec(), why.c_str(), skipped);
    return;
  }
  ROS_ERROR_THROTTLE(5.0, "[orchard_mapping::OctomapServer::cloudCallback] malformed cloud skipped (frame '%s', "
                          "stamp %.3f): %s (%zu skipped so far)", cloud.header.frame_id.c_str(),
                     cloud.header.stamp.toSec(), why.c_str(), skipped);
}

void OctomapServer::publishTimer(const ros::TimerEvent&)
{
  if (map_changed_)
    publishAll(ros::Time::now());
}

bool OctomapServer::wanted(MapProduct product, const ros::Publisher& pub)
{
  // A latched product no one reads now is built when its first subscriber connects (onConnect).
  if (pub.getNumSubscribers() > 0)
  {
    stale_[product] = false;
    return true;
  }
  if (config_.latch)
    stale_[product] = true;
  return false;
}

void OctomapServer::onConnect(MapProduct product)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (!stale_[product])
    return;
  stale_[product] = false;
  publishProducts(products_stamp_, {product});
}

void OctomapServer::publishAll(const ros::Time& stamp)
{
  std::lock_guard<std::mutex> lock(mutex_);
  map_changed_ = false;
  products_stamp_ = stamp;
  std::vector<MapProduct> products;
  const std::pair<MapProduct, const ros::Publisher*> pubs[] = {
      {MapProduct::kBinary, &binary_pub_}, {MapProduct::kCenters, &centers_pub_},
      {MapProduct::kMarkers, &markers_pub_}, {MapProduct::kProjected, &projected_pub_}};
  for (const auto& p : pubs)
    if (wanted(p.first, *p.second))
      products.push_back(p.first);
  publishProducts(stamp, products);
}

void OctomapServer::publishProducts(const ros::Time& stamp, const std::vector<MapProduct>& products)
{
  std_msgs::Header header;
  header.frame_id = config_.frame_id;
  header.stamp = stamp;
  const auto want = [&](MapProduct p) { return std::find(products.begin(), products.end(), p) != products.end(); };
  if (want(MapProduct::kBinary))
    binary_pub_.publish(binaryMessage(header));
  if (want(MapProduct::kCenters) || want(MapProduct::kMarkers))
  {
    CenterOptions options;
    options.min_z = config_.occupancy_min_z;
    options.max_z = config_.occupancy_max_z;
    options.filter_speckles = config_.filter_speckles;
    options.at_resolution = config_.centers_at_resolution;
    try
    {
      const std::vector<Point3> centers = occupiedCenters(*tree_, options);
      if (want(MapProduct::kCenters))
        centers_pub_.publish(centersMessage(header, centers));
      if (want(MapProduct::kMarkers))
        markers_pub_.publish(markersMessage(header, centers));
    }
    catch (const std::length_error& e)
    {
      ROS_ERROR_THROTTLE(10.0, "[orchard_mapping::OctomapServer] voxel centres and markers not published: %s", e.what());
    }
  }
  if (want(MapProduct::kProjected))
    projected_pub_.publish(projectedMessage(header, stamp));
}

orchard_msgs::Octomap OctomapServer::binaryMessage(const std_msgs::Header& header) const
{
  orchard_msgs::Octomap msg;
  msg.header = header;
  msg.binary = true;
  msg.id = tree_->getTreeType();
  msg.resolution = tree_->getResolution();
  std::stringstream data;
  tree_->writeBinaryData(data);
  const std::string bytes = data.str();
  msg.data.assign(bytes.begin(), bytes.end());
  return msg;
}

sensor_msgs::PointCloud2 OctomapServer::centersMessage(const std_msgs::Header& header,
                                                       const std::vector<Point3>& centers) const
{
  sensor_msgs::PointCloud2 cloud;
  cloud.header = header;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(centers.size());
  sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
  for (const Point3& p : centers)
  {
    *x = static_cast<float>(p.x);
    *y = static_cast<float>(p.y);
    *z = static_cast<float>(p.z);
    ++x;
    ++y;
    ++z;
  }
  return cloud;
}

visualization_msgs::MarkerArray OctomapServer::markersMessage(const std_msgs::Header& header,
                                                              const std::vector<Point3>& centers) const
{
  // One CUBE_LIST per voxel size, as octomap_server; here every cube at the map resolution.
  visualization_msgs::MarkerArray markers;
  visualization_msgs::Marker m;
  m.header = header;
  m.ns = "map";
  m.id = 0;
  m.type = visualization_msgs::Marker::CUBE_LIST;
  m.action = centers.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = tree_->getResolution();
  m.color.a = 1.0;
  double zmin = 0.0, zmax = 1.0;
  if (!centers.empty())
  {
    zmin = zmax = centers.front().z;
    for (const Point3& p : centers)
    {
      zmin = std::min(zmin, p.z);
      zmax = std::max(zmax, p.z);
    }
  }
  m.points.reserve(centers.size());
  m.colors.reserve(centers.size());
  for (const Point3& p : centers)
  {
    geometry_msgs::Point gp;
    gp.x = p.x;
    gp.y = p.y;
    gp.z = p.z;
    m.points.push_back(gp);
    const double h =
        (1.0 - std::min(std::max((p.z - zmin) / std::max(zmax - zmin, 1e-9), 0.0), 1.0)) * config_.color_factor;
    std_msgs::ColorRGBA c;
    double r, g, b;
    heightColor(h, &r, &g, &b);
    c.r = static_cast<float>(r);
    c.g = static_cast<float>(g);
    c.b = static_cast<float>(b);
    c.a = 1.0f;
    m.colors.push_back(c);
  }
  markers.markers.push_back(m);
  return markers;
}

nav_msgs::OccupancyGrid OctomapServer::projectedMessage(const std_msgs::Header& header, const ros::Time& stamp) const
{
  const ProjectedGrid grid = projectMap(*tree_, config_.occupancy_min_z, config_.occupancy_max_z);
  nav_msgs::OccupancyGrid msg;
  msg.header = header;
  msg.info.map_load_time = stamp;
  msg.info.resolution = static_cast<float>(grid.resolution);
  msg.info.width = grid.width;
  msg.info.height = grid.height;
  msg.info.origin.position.x = grid.origin_x;
  msg.info.origin.position.y = grid.origin_y;
  msg.info.origin.orientation.w = 1.0;
  msg.data.assign(grid.data.begin(), grid.data.end());
  return msg;
}

bool OctomapServer::saveMap(orchard_msgs::SaveMap::Request& req, orchard_msgs::SaveMap::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  std::string error;
  // Binary: writeBinaryConst keeps the probabilities of the live map. Atomic: a full disk or a
  // device at the path leaves the old file, never half a map.
  res.success = orchard_plumbing::saveMapFile(*tree_, req.filename, &error);
  std::ostringstream s;
  if (res.success)
    s << "saved " << tree_->size() << " nodes at " << tree_->getResolution() << " m to " << req.filename;
  else
    s << "could not save the map: " << error;
  res.message = s.str();
  if (res.success)
    ROS_INFO("[orchard_mapping::OctomapServer::saveMap] %s", res.message.c_str());
  else
    ROS_ERROR("[orchard_mapping::OctomapServer::saveMap] %s", res.message.c_str());
  return true;
}

bool OctomapServer::resetMap(orchard_msgs::ResetMap::Request& req, orchard_msgs::ResetMap::Response& res)
{
  const bool box = req.min.x < req.max.x && req.min.y < req.max.y && req.min.z < req.max.z;
  if (box)
    return clearBbx(req, res);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tree_->clear();
  }
  res.success = true;
  res.message = "map cleared";
  ROS_INFO("[orchard_mapping::OctomapServer::resetMap] map cleared");
  publishAll(ros::Time::now());
  return true;
}

bool OctomapServer::clearBbx(orchard_msgs::ResetMap::Request& req, orchard_msgs::ResetMap::Response& res)
{
  if (!(req.min.x < req.max.x && req.min.y < req.max.y && req.min.z < req.max.z))
  {
    res.success = false;
    res.message = "the box needs min < max on every axis";
    return true;
  }
  std::size_t changed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    changed = clearBox(*tree_, octomap::point3d(req.min.x, req.min.y, req.min.z),
                       octomap::point3d(req.max.x, req.max.y, req.max.z));
  }
  std::ostringstream s;
  s << "cleared " << changed << " leaves in the box";
  res.success = true;
  res.message = s.str();
  ROS_INFO("[orchard_mapping::OctomapServer::clearBbx] %s", res.message.c_str());
  publishAll(ros::Time::now());
  return true;
}

}  // namespace orchard_mapping
