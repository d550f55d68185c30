// hood_make_scene: regenerates the bundled default scene (mannequin, garments, motion bags).
#include <CLI/CLI.hpp>

#include <iostream>

#include "hood_cloth/ros/default_scene_files.h"

int main(int argc, char** argv) {
  std::string data_dir;
  CLI::App app{"Write the default scene's mannequin, garments and motion bags (deterministic)."};
  app.add_option("data_dir", data_dir, "output folder (the package's data/)")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    hood_cloth::write_default_scene_files(data_dir);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "hood_make_scene: " << e.what() << "\n";
    return 1;
  }
}
