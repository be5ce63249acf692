// PNG images, 8-bit RGB, through libpng (target vbd_png, alias vbd::png: apps/png/). Only the
// programs that write or read pictures link it: the `vbd` app (render), bench_error_time and
// the tests of this code. The libraries (vbd::vbd, vbd::io, vbd::scene) have no image code
// and no libpng; neither is installed with them.
//
// The writer emits 8-bit RGB, not interlaced, with libpng's default row filters and zlib
// compression. The reader decodes any PNG libpng does: every bit depth (1, 2, 4, 8, 16), grey,
// grey + alpha, palette (with or without tRNS), RGB, RGBA, interlaced or not; 16-bit samples
// are reduced to 8 bits, alpha is dropped and grey is expanded, so the result is always 8-bit
// RGB. Chunk CRCs and the zlib Adler-32 are checked (an error, not a warning).
//
// Errors are vbd::InvalidInput naming the file (or "<memory>") and what was wrong: libpng's
// messages are caught and rethrown, never printed, and libpng never aborts the program.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vbd::io {

// An 8-bit RGB image: rgb holds 3·width·height bytes, row-major, top row first.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

// Largest image either direction handles (pixels): keeps 3·w·h far from size_t / int limits
// and a corrupt header from asking for gigabytes.
inline constexpr std::uint64_t max_png_pixels = std::uint64_t{1} << 28;

// The PNG file bytes of an image. rgb.size() must be 3·width·height (width, height ≥ 1,
// width·height ≤ max_png_pixels), else InvalidInput.
std::vector<std::uint8_t> encode_png(int width, int height, std::span<const std::uint8_t> rgb);

// Writes encode_png(width, height, rgb) to path (in place: callers that must never leave a
// partial file write to a temporary name and rename, as `vbd render` does). InvalidInput
// naming the path if the image is malformed or the file cannot be written.
void write_png(const std::string& path, int width, int height, std::span<const std::uint8_t> rgb);

// Decodes PNG bytes (see above for what is supported) to 8-bit RGB. name appears in error
// messages.
RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& name = "<memory>");

// Reads and decodes a PNG file: a regular file only (never a FIFO or a device), at most
// 256 MiB, checked before a byte is read (vbd::read_input_file). InvalidInput naming the path
// on I/O or format errors.
RgbImage read_png(const std::string& path);

}  // namespace vbd::io
