// libFuzzer harness: load_mesh_from_memory() (assimp, welding, validate_mesh). The first byte
// picks the format hint and the options; the rest is the file. Any exception other than
// hood_cloth::Error (the loader's documented MeshError) is a bug, and so is a loaded mesh that
// breaks the loader's guarantees.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_common.h"
#include "hood_cloth/mesh/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kFormats[] = {"obj", "ply", "stl", ""};
  const std::uint8_t selector = data[0];
  hood_cloth::MeshLoadOptions options;
  options.validate = (selector & 0x04) == 0;
  options.validation.remove_degenerate = (selector & 0x08) == 0;
  options.validation.remove_unreferenced = (selector & 0x10) == 0;
  options.validation.fix_orientation = (selector & 0x20) == 0;
  options.weld_tolerance = (selector & 0x40) ? 1e-3 : 1e-9;
  options.scale = (selector & 0x80) ? 0.01 : 1.0;
  try {
    const hood_cloth::TriMesh mesh = hood_cloth::load_mesh_from_memory(
        data + 1, size - 1, kFormats[selector & 3], "fuzz", options);
    if (mesh.num_faces() == 0 || (options.validate && !mesh.vertices.allFinite())) std::abort();
    for (int f = 0; f < mesh.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) {
        if (mesh.faces(f, k) < 0 || mesh.faces(f, k) >= mesh.num_vertices()) std::abort();
      }
    }
    hood_cloth::fuzz::accepted("mesh");
  } catch (const hood_cloth::Error& e) {
    hood_cloth::fuzz::rejected(e);
  }
  return 0;
}
