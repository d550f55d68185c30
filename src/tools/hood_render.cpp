// hood_render: a PNG of scenes at rest, or of one frame of a simulated garment bag.
#include <CLI/CLI.hpp>

#include <iostream>

#include "hood_cloth/ros/render_scene.h"

int main(int argc, char** argv) {
  hood_cloth::RenderSceneOptions o;
  CLI::App app{"Render scenes (one panel each) at rest, or one frame of a garment bag, to PNG."};
  app.add_option("scenes", o.scenes, "scene YAML files")->required()->check(CLI::ExistingFile);
  app.add_option("-b,--garment-bag", o.garment_bag, "garment bag written by hood_sim");
  app.add_option("-t,--time", o.time, "s from the bag's first frame (default: middle)");
  app.add_option("-o,--output", o.output, "PNG to write")->required();
  app.add_option("--width", o.width, "panel width (px)");
  app.add_option("--height", o.height, "panel height (px)");
  CLI11_PARSE(app, argc, argv);
  try {
    hood_cloth::render_scenes(o);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "hood_render: " << e.what() << "\n";
    return 1;
  }
}
