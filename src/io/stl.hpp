#pragma once
/// Binary STL output of voxel surface meshes.
#include <string>

#include "geometry/voxel_mesh.hpp"

namespace fgs::io {

/// Binary STL bytes of `mesh` (coordinates in mm, the mesh grid's world frame; facet normals set).
/// `header` (at most 80 bytes, padded with spaces) must not start with "solid".
std::string encode_stl(const geometry::VoxelMesh& mesh, const std::string& header);

}  // namespace fgs::io
