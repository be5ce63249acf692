/// \file
/// Reading an untrusted input file whole, the way every vbd reader does: only a regular file
/// (or a symbolic link to one) is read; a FIFO is never opened (it would block), a device
/// (/dev/zero never ends) or a directory is refused, and the size is checked against the cap
/// before a byte is read. Errors are vbd::InvalidInput "<path>: <what was expected>".
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace vbd {

/// The cap of the mesh readers (tet and surface meshes, frame files): 256 MiB.
inline constexpr std::uintmax_t max_mesh_file_bytes = std::uintmax_t(256) << 20;

/// The whole file; `kind` names it in the size message ("a mesh file", "a PNG file").
std::string read_input_file(const std::filesystem::path& path,
                            std::uintmax_t max_bytes = max_mesh_file_bytes,
                            const char* kind = "a mesh file");

}  // namespace vbd
