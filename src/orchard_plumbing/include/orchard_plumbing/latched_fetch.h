// Read a latched topic only when its message is needed: subscribe on a private callback queue,
// wait for what the publishers send at connect (their latched message, or the next one), then
// unsubscribe. A publisher that builds its message only for subscribers (orchard_mapping's
// lazy map products) then builds it once per read instead of on every update.
#pragma once

#include <functional>
#include <string>

#include <boost/shared_ptr.hpp>
#include <ros/callback_queue.h>
#include <ros/node_handle.h>

namespace orchard_plumbing
{
/// Subscribes to `topic` (resolved in nh's namespace, so remaps apply) until a first message
/// arrives or `timeout_s` of wall time passes; hands every message received by then to `on_msg`
/// (the first, and any other publisher's that came with it). Returns how many it handed over.
template <class M>
std::size_t fetchLatched(const ros::NodeHandle& nh, const std::string& topic, double timeout_s,
                         const std::function<void(const boost::shared_ptr<const M>&)>& on_msg)
{
  ros::CallbackQueue queue;
  ros::NodeHandle private_queue(nh);
  private_queue.setCallbackQueue(&queue);
  std::size_t received = 0;
  ros::Subscriber sub = private_queue.subscribe<M>(
      topic, 4, [&](const boost::shared_ptr<const M>& msg) {
        ++received;
        on_msg(msg);
      });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (received == 0 && ros::ok() && ros::WallTime::now() < deadline)
    queue.callAvailable(ros::WallDuration(0.01));
  queue.callAvailable(ros::WallDuration(0.0));  // what other publishers sent with the first
  sub.shutdown();
  return received;
}

}  // namespace orchard_plumbing
