// hood_cloth/ClothNodelet: cloth_node as a nodelet (the same ClothNode class).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <exception>
#include <memory>

#include "hood_cloth/ros/cloth_node.h"

namespace hood_cloth {

class ClothNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      node_ = std::make_unique<ClothNode>(getNodeHandle(), getPrivateNodeHandle(), getName());
    } catch (const std::exception& e) {
      // The manager keeps running its other nodelets; this one stays inert and says why.
      NODELET_FATAL("%s", e.what());
    }
  }
  std::unique_ptr<ClothNode> node_;
};

}  // namespace hood_cloth

PLUGINLIB_EXPORT_CLASS(hood_cloth::ClothNodelet, nodelet::Nodelet)
