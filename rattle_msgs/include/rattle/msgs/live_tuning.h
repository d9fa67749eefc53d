#pragma once
/// \file
/// A node's live tuning (dynamic_reconfigure) started the one way every node starts it: from the
/// settings file's values (not the .cfg defaults), calling the node back for each change after that.
#include <boost/thread/recursive_mutex.hpp>
#include <dynamic_reconfigure/server.h>
#include <ros/node_handle.h>

#include <cstdint>
#include <functional>
#include <utility>

namespace rattle {
namespace msgs {

template <typename Config>
class LiveTuning {
 public:
  /// The server on the node's private namespace `pnh`; nothing is served before start().
  explicit LiveTuning(const ros::NodeHandle& pnh) : server_(mutex_, pnh) {}
  LiveTuning(const LiveTuning&) = delete;
  LiveTuning& operator=(const LiveTuning&) = delete;

  /// Publishes `initial` as the server's values, then calls `on_change` (spin thread) for every
  /// change a client asks for. `on_change` may rewrite the config it gets (e.g. back to the old
  /// values of a refused change): the server reports what it leaves there. The server's first
  /// callback, which setCallback makes at once with the values it holds, changes nothing and is
  /// not passed on.
  void start(const Config& initial, std::function<void(Config&)> on_change) {
    {
      boost::recursive_mutex::scoped_lock lk(mutex_);
      server_.updateConfig(initial);
    }
    on_change_ = std::move(on_change);
    server_.setCallback([this](Config& c, uint32_t) {
      if (started_) on_change_(c);
      started_ = true;
    });
  }

 private:
  boost::recursive_mutex mutex_;
  dynamic_reconfigure::Server<Config> server_;
  std::function<void(Config&)> on_change_;
  bool started_{false};  ///< spin thread (the server's callbacks)
};

}  // namespace msgs
}  // namespace rattle
