// hood_bvh_to_bag: a BVH motion capture clip retargeted onto the mannequin as a body-motion bag.
#include <CLI/CLI.hpp>

#include <iostream>

#include "hood_cloth/ros/bvh_to_bag.h"

int main(int argc, char** argv) {
  hood_cloth::BvhToBagOptions o;
  std::string input, output;
  CLI::App app{
      "Retarget a BVH clip onto a URDF body (default: the mannequin); write a bag of "
      "JointState on /joint_states and world -> root on /tf, stamps from 1 s."};
  app.add_option("input", input, "BVH file")->required()->check(CLI::ExistingFile);
  app.add_option("output", output, "bag to write")->required();
  app.add_option("--map", o.map, "retargeting map (path or package:// URI)")->capture_default_str();
  app.add_option("--urdf", o.urdf, "target URDF (default: the built-in mannequin)");
  app.add_option("--rate", o.retarget.rate_hz, "output rate, Hz")->capture_default_str();
  app.add_option("--start", o.retarget.start, "start, s into the clip")->capture_default_str();
  app.add_option("--duration", o.retarget.duration, "duration, s (default: to the end)");
  app.add_option("--lead-in", o.retarget.lead_in, "s of easing in from the rest pose")
      ->capture_default_str();
  app.add_flag("!--no-progress", o.progress, "no progress line");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto result = hood_cloth::bvh_to_bag(input, output, o);
    std::cout << "wrote " << output << ": " << hood_cloth::describe_bvh_to_bag(result);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "hood_bvh_to_bag: " << e.what() << "\n";
    return 1;
  }
}
