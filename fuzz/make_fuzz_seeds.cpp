// Writes the seed files of fuzz/corpus/ that come from the project's own writers:
//   make_fuzz_seeds CORPUS_DIR
// mesh_files/ (save_mesh: OBJ, ASCII PLY, binary STL), mesh/ (the same behind fuzz_mesh's
// selector byte: 0 = obj, 1 = ply, 2 = stl, 3 = guess) and safetensors/ (a tiny model of
// random_model.h and a plain tensor file).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>

#include "grid_mesh.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/model/model_file.h"
#include "hood_cloth/model/safetensors.h"
#include "random_model.h"
#include "small_meshes.h"

namespace fs = std::filesystem;
using namespace hood_cloth;

namespace {

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The 0.5 m square of two triangles.
TriMesh square() { return testing::grid_mesh(2, 2, 0.5); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_fuzz_seeds CORPUS_DIR\n";
    return 2;
  }
  const fs::path root = argv[1];
  for (const char* dir : {"mesh_files", "mesh", "safetensors"}) fs::create_directories(root / dir);

  save_mesh(testing::tetrahedron(), (root / "mesh_files/tetrahedron.obj").string());
  save_mesh(square(), (root / "mesh_files/square.ply").string());
  save_mesh(testing::tetrahedron(), (root / "mesh_files/tetrahedron.stl").string());
  const std::pair<const char*, char> prefixed[] = {
      {"tetrahedron.obj", 0}, {"square.ply", 1}, {"tetrahedron.stl", 2}, {"square.ply", 3}};
  int i = 0;
  for (const auto& [file, selector] : prefixed) {
    write_all(root / "mesh" / ("seed_" + std::to_string(i++) + "_" + file),
              std::string(1, selector) + read_all(root / "mesh_files" / file));
  }

  NetworkConfig config;
  config.latent_size = 2;
  config.mlp_hidden_layers = 1;
  config.num_coarse_levels = 0;
  config.schedule = "f";
  config.node_type_embedding_size = 1;
  config.level_embedding_size = 1;
  save_model(testing::random_model(config), (root / "safetensors/tiny_model.safetensors").string());

  TensorFile plain;
  plain.metadata["note"] = "fuzz seed";
  plain.tensors["a"] = Tensor::from_f32({2, 3}, {1, 2, 3, 4, 5, 6});
  plain.tensors["b"] = Tensor::from_f64({}, {0.5});
  Tensor empty;
  empty.dtype = DType::kU8;
  empty.shape = {0, 4};
  plain.tensors["c"] = empty;
  Tensor ints;
  ints.dtype = DType::kI64;
  ints.shape = {1};
  ints.bytes.assign(8, 0);
  ints.bytes[0] = 7;
  plain.tensors["d"] = ints;
  write_safetensors(plain, (root / "safetensors/plain.safetensors").string());
  std::cout << "make_fuzz_seeds: wrote seeds under " << root << "\n";
  return 0;
}
