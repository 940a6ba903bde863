#include "mesh_io.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "narrate/core/error.hpp"

namespace narrate::sim {
namespace {

namespace fs = std::filesystem;

// Merges identical vertices so that the mesh is a connected surface (STL repeats them).
class VertexPool {
 public:
  int add(const Vec3& v) {
    const std::array<double, 3> key{v.x(), v.y(), v.z()};
    const auto [it, fresh] = index_.emplace(key, static_cast<int>(mesh.vertices.size()));
    if (fresh) mesh.vertices.push_back(v);
    return it->second;
  }
  Mesh mesh;

 private:
  std::map<std::array<double, 3>, int> index_;
};

}  // namespace

Mesh read_mesh(const std::string& path, const std::string& owner) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".stl")
    throw InputError(owner + ": mesh '" + path + "' has format '" + ext +
                     "'; only STL meshes are supported");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(owner + ": cannot read mesh '" + path + "'");
  const std::string data((std::istreambuf_iterator<char>(in)), {});
  VertexPool pool;
  auto add_triangle = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    pool.mesh.triangles.push_back({pool.add(a), pool.add(b), pool.add(c)});
  };
  // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. Its size says it exactly.
  std::uint32_t count = 0;
  if (data.size() >= 84) std::memcpy(&count, data.data() + 80, 4);
  if (data.size() >= 84 && data.size() == 84 + 50ull * count) {
    for (std::uint32_t t = 0; t < count; ++t) {
      const char* p = data.data() + 84 + 50ull * t + 12;  // skip the normal
      Vec3 v[3];
      for (int k = 0; k < 3; ++k) {
        float xyz[3];
        std::memcpy(xyz, p + 12 * k, 12);
        v[k] = Vec3(xyz[0], xyz[1], xyz[2]);
      }
      add_triangle(v[0], v[1], v[2]);
    }
  } else {
    std::istringstream s(data);
    std::string word;
    std::vector<Vec3> corner;
    while (s >> word) {
      if (word != "vertex") continue;
      Vec3 v;
      if (!(s >> v.x() >> v.y() >> v.z()))
        throw InputError(owner + ": mesh '" + path + "': malformed ASCII STL vertex");
      corner.push_back(v);
      if (corner.size() == 3) {
        add_triangle(corner[0], corner[1], corner[2]);
        corner.clear();
      }
    }
  }
  if (pool.mesh.triangles.empty() || pool.mesh.vertices.size() < 4)
    throw InputError(owner + ": mesh '" + path + "' has no usable triangles");
  for (const Vec3& v : pool.mesh.vertices)
    if (!v.allFinite()) throw InputError(owner + ": mesh '" + path + "' has non-finite vertices");
  return pool.mesh;
}

}  // namespace narrate::sim
