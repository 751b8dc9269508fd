// Nodelet shell around OctomapServer (octomap_server's octomap_server_nodelet.cpp).
#include <memory>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include "orchard_mapping/octomap_server.h"

namespace orchard_mapping
{
class OctomapServerNodelet : public nodelet::Nodelet
{
public:
  void onInit() override
  {
    NODELET_DEBUG("[orchard_mapping::OctomapServerNodelet::onInit]");
    // Single-threaded handles: this nodelet's callbacks run one at a time.
    server_.reset(new OctomapServer(getNodeHandle(), getPrivateNodeHandle()));
  }

private:
  std::unique_ptr<OctomapServer> server_;
};
}  // namespace orchard_mapping

PLUGINLIB_EXPORT_CLASS(orchard_mapping::OctomapServerNodelet, nodelet::Nodelet)
