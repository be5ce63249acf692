// PNG images, 8-bit RGB, with no dependency (PNG: ISO/IEC 15948 / W3C PNG 2nd ed.; zlib: RFC 1950;
// deflate: RFC 1951).
//
// The writer compresses with a small deflate of its own: LZ77 over a 32 KiB window (hash chains)
// coded with the fixed Huffman tables (RFC 1951 §3.2.6), falling back to stored blocks when that
// would be larger. Each row picks the PNG filter (None, Sub, Up, Average, Paeth) with the smallest
// sum of absolute filtered bytes, the usual heuristic. Flat backgrounds compress to a few percent.
//
// The reader decodes what the writer writes and, more generally, any non-interlaced 8-bit RGB or
// RGBA / grey PNG with stored, fixed or dynamic Huffman blocks; it checks every chunk CRC and the
// zlib Adler-32, so tests can validate files byte for byte.
//
// Errors are vbd::InvalidInput naming the file (or "<memory>") and what was wrong.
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

// The PNG file bytes of an image. rgb.size() must be 3·width·height (width, height ≥ 1),
// else InvalidInput.
std::vector<std::uint8_t> encode_png(int width, int height, std::span<const std::uint8_t> rgb);

// Writes encode_png(width, height, rgb) to path. InvalidInput naming the path if the image is
// malformed or the file cannot be written.
void write_png(const std::string& path, int width, int height, std::span<const std::uint8_t> rgb);

// Decodes PNG bytes (see above for what is supported); alpha is dropped, grey is expanded to RGB.
// name appears in error messages.
RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& name = "<memory>");

// Reads and decodes a PNG file. InvalidInput naming the path on I/O or format errors.
RgbImage read_png(const std::string& path);

// CRC-32 (ISO 3309, as in PNG chunks) and Adler-32 (RFC 1950) of a byte range, for tests.
std::uint32_t crc32(std::span<const std::uint8_t> bytes);
std::uint32_t adler32(std::span<const std::uint8_t> bytes);

}  // namespace vbd::io
