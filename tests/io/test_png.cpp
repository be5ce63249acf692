// PNG writer and reader (apps/png/vbd_png/png.hpp, on libpng): a file written by zlib
// (dynamic Huffman blocks, all five row filters, split IDAT, an ancillary chunk) decoded
// exactly, round trips of flat, gradient and noise images, the chunk structure and checksums of
// written files (checked here with zlib), the zlib stream of a written file, compression of flat
// images, the PNG variants beyond 8-bit RGB (written here with libpng itself: 16-bit, palette
// with and without tRNS, 1-bit grey, grey + alpha, interlaced), and errors (which name the
// file and print nothing).
#include "vbd_png/png.hpp"

#include <gtest/gtest.h>
#include <png.h>
#include <zlib.h>

#include <algorithm>
#include <csetjmp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "vbd/core/error.hpp"

namespace vbd::io {
namespace {

void expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const InvalidInput& e) {
    const std::string msg = e.what();
    for (const auto& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
    return;
  }
  ADD_FAILURE() << "no InvalidInput thrown";
}

std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
}

void put_be32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + k] = static_cast<std::uint8_t>(v >> (24 - 8 * k));
}

// zlib's CRC-32 (the one of PNG chunks) and Adler-32.
std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(
      ::crc32(::crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}
std::uint32_t adler32_of(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(
      ::adler32(::adler32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}

// Recomputes the CRC of the chunk whose length field is at `at` (after editing its data).
void fix_crc(std::vector<std::uint8_t>& png, std::size_t at) {
  const std::uint32_t len = be32(png, at);
  put_be32(png, at + 8 + len, crc32_of(std::span<const std::uint8_t>(png.data() + at + 4, len + 4)));
}

std::vector<std::uint8_t> pattern(int w, int h, const std::function<int(int, int, int)>& f) {
  std::vector<std::uint8_t> rgb;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) rgb.push_back(static_cast<std::uint8_t>(f(x, y, c) & 0xff));
  return rgb;
}

// A 24×12 RGB file written by zlib at level 9 (dynamic Huffman), rows filtered with types
// 0,1,2,3,4,0,... in turn, IDAT split in two, with a tEXt chunk. Pixel (x, y) is
// (x² + 3y, 11x + 5y², 60·(x/4) + 20y) mod 256.
const std::vector<std::uint8_t> ZLIB_PNG = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x18, 0x00, 0x00, 0x00, 0x0c, 0x08, 0x02, 0x00, 0x00, 0x00, 0xf7, 0x52, 0xea,
    0x22, 0x00, 0x00, 0x00, 0x14, 0x74, 0x45, 0x58, 0x74, 0x43, 0x6f, 0x6d, 0x6d, 0x65, 0x6e, 0x74,
    0x00, 0x7a, 0x6c, 0x69, 0x62, 0x20, 0x6c, 0x65, 0x76, 0x65, 0x6c, 0x20, 0x39, 0x1c, 0xc9, 0xd2,
    0xbe, 0x00, 0x00, 0x00, 0x28, 0x49, 0x44, 0x41, 0x54, 0x78, 0xda, 0xad, 0x90, 0x3f, 0x68, 0x13,
    0x71, 0x14, 0xc7, 0xdf, 0xe5, 0x2e, 0x49, 0xf3, 0x5e, 0x92, 0x4b, 0x5f, 0x2e, 0xc9, 0x15, 0xb1,
    0x69, 0x1a, 0xa5, 0x27, 0xbf, 0xab, 0x7f, 0x10, 0xac, 0xc3, 0x81, 0xd7, 0xea, 0xa8, 0x16, 0x31,
    0xc5, 0xff, 0x28, 0x9c, 0x4b, 0x00, 0x00, 0x01, 0xc3, 0x49, 0x44, 0x41, 0x54, 0x3f, 0xa0, 0x48,
    0xbd, 0xc5, 0x41, 0x3b, 0xb8, 0x5c, 0x25, 0x2e, 0x2a, 0xd8, 0x49, 0xaf, 0x3a, 0x58, 0x1d, 0x6c,
    0x06, 0x85, 0x96, 0x40, 0x75, 0xb8, 0x21, 0xea, 0xe0, 0xa2, 0xf5, 0x70, 0x52, 0x44, 0x1c, 0x7a,
    0x83, 0x8a, 0xe8, 0xe0, 0x72, 0x6a, 0x70, 0x93, 0x1a, 0x8a, 0x50, 0x70, 0x11, 0x21, 0xf0, 0x1d,
    0x3e, 0x7c, 0xe1, 0xfb, 0xe0, 0x7d, 0x00, 0x00, 0x24, 0x02, 0xa5, 0x08, 0xa9, 0x0a, 0xe4, 0x4c,
    0xab, 0x6f, 0xc4, 0xda, 0x34, 0x66, 0xed, 0x38, 0x60, 0xd9, 0x47, 0xdd, 0x43, 0xa7, 0x5d, 0xe7,
    0x9c, 0x3b, 0x3d, 0xed, 0x7a, 0x57, 0xfc, 0xc5, 0xeb, 0xfe, 0xb3, 0x3b, 0xfe, 0x87, 0xfb, 0x3e,
    0x3c, 0x8c, 0x2a, 0x4f, 0xa2, 0x7d, 0xcb, 0xd1, 0x99, 0xd7, 0x91, 0x17, 0x9a, 0x8f, 0xbe, 0x98,
    0x9f, 0xbe, 0x9b, 0xbd, 0xbf, 0x4c, 0x49, 0x8e, 0x6b, 0x9d, 0x43, 0x32, 0x41, 0x9c, 0x20, 0x49,
    0x56, 0x8a, 0x80, 0x08, 0x32, 0x04, 0x2a, 0x59, 0xbd, 0x04, 0x79, 0x82, 0x02, 0x41, 0x89, 0xac,
    0x3e, 0x82, 0x0d, 0x04, 0x1b, 0x09, 0xca, 0x64, 0x55, 0x08, 0xaa, 0x04, 0x9b, 0x09, 0x86, 0xc8,
    0xda, 0x42, 0x20, 0x08, 0x86, 0x09, 0x62, 0xb2, 0xaa, 0x75, 0x27, 0x89, 0xaa, 0x11, 0x63, 0x94,
    0x19, 0x15, 0xc6, 0x38, 0x1b, 0x09, 0xc6, 0x24, 0x63, 0x0f, 0x63, 0x8a, 0x0d, 0x64, 0x24, 0xc6,
    0x34, 0x63, 0x86, 0x8d, 0x2c, 0xa3, 0xca, 0x98, 0x63, 0x9c, 0xe5, 0x05, 0x66, 0xcc, 0x33, 0x6a,
    0x8c, 0x05, 0x36, 0x8a, 0x37, 0xb0, 0xc4, 0x38, 0xd7, 0x99, 0xcb, 0xd5, 0x3f, 0xaf, 0xad, 0x45,
    0x93, 0xff, 0xcd, 0xd6, 0x3a, 0x57, 0xd7, 0x7b, 0x50, 0x2f, 0x3a, 0xb9, 0x19, 0x27, 0x7f, 0xd3,
    0xd1, 0xef, 0x3a, 0xe5, 0xc5, 0x86, 0xe1, 0x37, 0x76, 0x3e, 0x6d, 0xd8, 0x2f, 0x1b, 0xe3, 0x6f,
    0xc3, 0x53, 0xef, 0xc3, 0xf3, 0x5f, 0xc3, 0x99, 0x9f, 0xe1, 0xbc, 0xa4, 0xb7, 0xd2, 0xfa, 0x9b,
    0x92, 0x1e, 0x0d, 0xea, 0xea, 0x70, 0x6d, 0xfb, 0xee, 0xda, 0xe1, 0xbd, 0x35, 0xf7, 0x60, 0x6d,
    0xfe, 0x98, 0x17, 0x38, 0xde, 0x8f, 0x29, 0x6f, 0xe0, 0x82, 0x27, 0xb1, 0xef, 0x76, 0x49, 0xf6,
    0xa8, 0xd6, 0x9d, 0x64, 0x97, 0x8f, 0xc7, 0x04, 0xca, 0x02, 0x15, 0x81, 0x71, 0x61, 0x24, 0x04,
    0x26, 0x05, 0xf6, 0x08, 0x4c, 0x89, 0x05, 0x14, 0x48, 0x02, 0xd3, 0x02, 0x33, 0xc2, 0xc8, 0x0a,
    0x54, 0x05, 0xe6, 0x04, 0xce, 0x0a, 0x83, 0x05, 0xe6, 0x05, 0x6a, 0x4d, 0x2c, 0x34, 0x8d, 0x62,
    0x13, 0x4b, 0x4d, 0x9c, 0x6b, 0x76, 0x64, 0x4f, 0xfc, 0xaf, 0xec, 0x35, 0x9e, 0xf8, 0xbb, 0x87,
    0xfe, 0x76, 0x50, 0x5e, 0x0d, 0x06, 0x31, 0x18, 0x2a, 0x04, 0x5b, 0x07, 0x94, 0x11, 0xa1, 0x8c,
    0xed, 0x52, 0xc6, 0x47, 0x95, 0x93, 0xfb, 0xed, 0xa9, 0x23, 0xf6, 0xa5, 0x49, 0xfb, 0xd6, 0x59,
    0x7b, 0xc9, 0xad, 0xbf, 0xb8, 0x5c, 0xff, 0x78, 0xad, 0xbe, 0x7a, 0xbb, 0xde, 0x7f, 0xaf, 0xb5,
    0xe7, 0x41, 0x6b, 0xf2, 0x71, 0xeb, 0xea, 0xf3, 0xd6, 0xd2, 0xab, 0xf6, 0xbb, 0x95, 0x76, 0xec,
    0x73, 0x7b, 0xdb, 0xb7, 0xb6, 0x54, 0x39, 0x11, 0x76, 0x45, 0xf6, 0x6f, 0xe2, 0x24, 0x93, 0x68,
    0x45, 0x14, 0x25, 0x80, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82
};

int zlib_png_pixel(int x, int y, int c) {
  return c == 0 ? x * x + 3 * y : c == 1 ? 11 * x + 5 * y * y : 60 * (x / 4) + 20 * y;
}

TEST(Png, DecodesFileWrittenByZlib) {
  const RgbImage img = decode_png(ZLIB_PNG);
  ASSERT_EQ(img.width, 24);
  ASSERT_EQ(img.height, 12);
  EXPECT_EQ(img.rgb, pattern(24, 12, zlib_png_pixel));
}

TEST(Png, RoundTripsFlatGradientAndNoise) {
  std::mt19937 rng(7);
  const std::vector<std::pair<int, int>> sizes = {{1, 1}, {2, 3}, {17, 5}, {640, 48}};
  for (const auto& [w, h] : sizes) {
    const std::vector<std::vector<std::uint8_t>> images = {
        pattern(w, h, [](int, int, int c) { return 40 + 10 * c; }),
        pattern(w, h, [](int x, int y, int c) { return x * (c + 1) + 3 * y; }),
        pattern(w, h, [&](int, int, int) { return static_cast<int>(rng() & 0xff); }),
        pattern(w, h, [&](int x, int y, int c) {
          return (x / 7 + y / 5) % 2 ? 200 - c : static_cast<int>(rng() % 4);
        })};
    for (std::size_t k = 0; k < images.size(); ++k) {
      const std::vector<std::uint8_t> png = encode_png(w, h, images[k]);
      const RgbImage back = decode_png(png);
      EXPECT_EQ(back.width, w);
      EXPECT_EQ(back.height, h);
      EXPECT_EQ(back.rgb, images[k]) << w << "x" << h << " image " << k;
    }
  }
}

TEST(Png, LongRepeatsAcrossTheWindowRoundTrip) {
  // 256-pixel period rows: matches at distances near and beyond 32 KiB and of maximal length.
  const int w = 3000, h = 40;
  const auto rgb = pattern(w, h, [](int x, int y, int c) { return (x % 97) * 3 + c + (y % 3); });
  EXPECT_EQ(decode_png(encode_png(w, h, rgb)).rgb, rgb);
}

TEST(Png, WrittenFileHasValidChunksAndChecksums) {
  const int w = 33, h = 9;
  const auto rgb = pattern(w, h, [](int x, int y, int c) { return x * 7 + y * 3 + c * 50; });
  const std::vector<std::uint8_t> png = encode_png(w, h, rgb);
  const std::vector<std::uint8_t> sig = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  ASSERT_GE(png.size(), 8U);
  EXPECT_TRUE(std::equal(sig.begin(), sig.end(), png.begin()));
  std::size_t at = 8;
  std::vector<std::string> types;
  std::vector<std::uint8_t> idat;
  while (at + 12 <= png.size()) {
    const std::uint32_t len = be32(png, at);
    ASSERT_LE(at + 12 + len, png.size());
    const std::string type(png.begin() + static_cast<std::ptrdiff_t>(at + 4),
                           png.begin() + static_cast<std::ptrdiff_t>(at + 8));
    types.push_back(type);
    const std::span<const std::uint8_t> covered(png.data() + at + 4, len + 4);
    EXPECT_EQ(crc32_of(covered), be32(png, at + 8 + len)) << type;
    if (type == "IHDR") {
      ASSERT_EQ(len, 13U);
      EXPECT_EQ(be32(png, at + 8), std::uint32_t(w));
      EXPECT_EQ(be32(png, at + 12), std::uint32_t(h));
      EXPECT_EQ(png[at + 16], 8);  // bit depth
      EXPECT_EQ(png[at + 17], 2);  // RGB
      EXPECT_EQ(png[at + 20], 0);  // not interlaced
    }
    if (type == "IDAT") idat.insert(idat.end(), png.begin() + static_cast<std::ptrdiff_t>(at + 8),
                                    png.begin() + static_cast<std::ptrdiff_t>(at + 8 + len));
    at += 12 + len;
  }
  EXPECT_EQ(at, png.size());
  EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
  ASSERT_GE(idat.size(), 6U);
  EXPECT_EQ(idat[0] & 0x0f, 8);  // deflate
  EXPECT_EQ(((idat[0] << 8) | idat[1]) % 31, 0);
}

// The chunks of a PNG file in order: (type, data).
std::vector<std::pair<std::string, std::vector<std::uint8_t>>> chunks_of(
    const std::vector<std::uint8_t>& png) {
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> out;
  std::size_t at = 8;
  while (at + 12 <= png.size()) {
    const std::uint32_t len = be32(png, at);
    if (at + 12 + len > png.size()) break;
    out.emplace_back(std::string(png.begin() + static_cast<std::ptrdiff_t>(at + 4),
                                 png.begin() + static_cast<std::ptrdiff_t>(at + 8)),
                     std::vector<std::uint8_t>(png.begin() + static_cast<std::ptrdiff_t>(at + 8),
                                               png.begin() + static_cast<std::ptrdiff_t>(at + 8 + len)));
    at += 12 + len;
  }
  return out;
}

TEST(Png, NoiseImageDataIsOneValidZlibStream) {
  // Incompressible data over several IDAT chunks: their concatenation inflates (zlib checks
  // the Adler-32) to one filter byte (0..4) and 3w bytes per row, and ends with the Adler-32
  // of those bytes.
  std::mt19937 rng(3);
  const int w = 200, h = 150;  // 90 150 filtered bytes
  const auto rgb = pattern(w, h, [&](int, int, int) { return static_cast<int>(rng() & 0xff); });
  const std::vector<std::uint8_t> png = encode_png(w, h, rgb);
  std::vector<std::uint8_t> z;
  for (const auto& [type, data] : chunks_of(png))
    if (type == "IDAT") z.insert(z.end(), data.begin(), data.end());
  ASSERT_GE(z.size(), 6U);
  const std::size_t expected = std::size_t(h) * (3 * w + 1);
  std::vector<std::uint8_t> raw(expected + 1);
  uLongf raw_len = static_cast<uLongf>(raw.size());
  ASSERT_EQ(::uncompress(raw.data(), &raw_len, z.data(), static_cast<uLong>(z.size())), Z_OK);
  ASSERT_EQ(raw_len, expected);
  raw.resize(raw_len);
  EXPECT_EQ(be32(z, z.size() - 4), adler32_of(raw));
  for (int y = 0; y < h; ++y) EXPECT_LE(raw[std::size_t(y) * (3 * w + 1)], 4) << "row " << y;
  EXPECT_EQ(decode_png(png).rgb, rgb);
}

TEST(Png, FlatImagesCompressWell) {
  const int w = 640, h = 480;
  const auto flat = pattern(w, h, [](int, int, int c) { return 30 + 20 * c; });
  // 921 600 bytes of pixels: require under 1 % (zlib's default level codes long runs of
  // 258-byte matches in a few bits each).
  const std::size_t limit = std::size_t(w) * h * 3 / 100;
  EXPECT_LT(encode_png(w, h, flat).size(), limit);
  // A vertical gradient (floor shading) is flat along rows after the Up / Sub filters.
  const auto grad = pattern(w, h, [](int, int y, int c) { return y / 2 + c; });
  EXPECT_LT(encode_png(w, h, grad).size(), limit);
}

TEST(Png, WriteAndReadFile) {
  const auto path = (std::filesystem::temp_directory_path() /
                     ("vbd_png_" + std::to_string(std::random_device{}()) + ".png")).string();
  const auto rgb = pattern(5, 4, [](int x, int y, int c) { return x * 40 + y * 9 + c; });
  write_png(path, 5, 4, rgb);
  const RgbImage back = read_png(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 4);
  EXPECT_EQ(back.rgb, rgb);
}

TEST(Png, BadImagesAndFilesAreRejected) {
  const std::vector<std::uint8_t> six(6, 0);
  expect_error([&] { write_png("/tmp/x.png", 2, 2, six); }, {"/tmp/x.png", "6 RGB bytes", "12"});
  expect_error([&] { encode_png(0, 2, {}); }, {"0x2", "at least 1x1"});
  expect_error([&] { encode_png(-3, 2, six); }, {"-3x2"});
  const std::vector<std::uint8_t> px(3, 0);
  expect_error([] { write_png("/nonexistent_dir_vbd/a.png", 1, 1, std::vector<std::uint8_t>(3)); },
               {"/nonexistent_dir_vbd/a.png", "cannot open"});
  expect_error([] { read_png("/nonexistent_dir_vbd/a.png"); },
               {"/nonexistent_dir_vbd/a.png", "cannot open"});

  const auto good = encode_png(4, 4, pattern(4, 4, [](int x, int y, int) { return x + y; }));
  ASSERT_EQ(std::string(good.begin() + 37, good.begin() + 41), "IDAT");  // after IHDR (8 + 25)
  // libpng's messages are rethrown: nothing may reach stderr.
  testing::internal::CaptureStderr();
  expect_error([&] { decode_png(std::vector<std::uint8_t>(good.begin(), good.begin() + 4), "f.png"); },
               {"f.png", "signature"});
  expect_error([&] { decode_png(std::vector<std::uint8_t>{}, "f.png"); }, {"f.png", "signature"});
  const std::string gif = "GIF89a\x04\x00\x04\x00\x80\x00\x00";
  expect_error([&] { decode_png(std::vector<std::uint8_t>(gif.begin(), gif.end()), "g.png"); },
               {"g.png", "not a PNG file"});
  auto bad_crc = good;
  bad_crc[20] ^= 1;  // inside IHDR
  expect_error([&] { decode_png(bad_crc, "f.png"); }, {"f.png", "IHDR", "CRC"});
  auto bad_text = ZLIB_PNG;
  bad_text[45] ^= 1;  // inside the tEXt chunk: an ancillary chunk's CRC is checked too
  expect_error([&] { decode_png(bad_text, "z.png"); }, {"z.png", "tEXt", "CRC"});
  expect_error([&] { decode_png(std::vector<std::uint8_t>(good.begin(), good.end() - 12), "f.png"); },
               {"f.png", "IEND"});
  for (const std::size_t keep : {std::size_t{20}, std::size_t{33}, std::size_t{45}, good.size() - 13}) {
    expect_error([&] { decode_png(std::vector<std::uint8_t>(good.begin(), good.begin() + keep), "t.png"); },
                 {"t.png", "truncated"});
  }
  // Corrupt the compressed data and fix up the chunk CRC: zlib's Adler-32 check must fail.
  auto bad_data = good;
  const std::uint32_t len = be32(bad_data, 33);
  bad_data[41 + len - 1] ^= 0x55;  // last Adler-32 byte
  fix_crc(bad_data, 33);
  expect_error([&] { decode_png(bad_data, "f.png"); }, {"f.png", "incorrect data check"});
  // A header asking for more than max_png_pixels, or for none.
  auto huge = good;
  put_be32(huge, 16, 100000);
  put_be32(huge, 20, 100000);
  fix_crc(huge, 8);
  expect_error([&] { decode_png(huge, "h.png"); }, {"h.png", "unsupported image size 100000x100000"});
  auto empty = good;
  put_be32(empty, 16, 0);
  fix_crc(empty, 8);
  expect_error([&] { decode_png(empty, "e.png"); },
               {"e.png", "Invalid IHDR data", "Image width is zero"});
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

// ---- PNG variants beyond 8-bit RGB, written with libpng ----------------------------------------

struct Variant {
  int bit_depth = 8;
  int color_type = PNG_COLOR_TYPE_RGB;
  int interlace = PNG_INTERLACE_NONE;
  std::vector<png_color> palette;
  std::vector<png_byte> trns;
};

Variant variant(int bit_depth, int color_type, int interlace = PNG_INTERLACE_NONE) {
  Variant v;
  v.bit_depth = bit_depth;
  v.color_type = color_type;
  v.interlace = interlace;
  return v;
}

// rows: the raw rows in the variant's format (big-endian 16-bit samples, packed low depths).
std::vector<std::uint8_t> write_with_libpng(int w, int h, const Variant& v,
                                            std::vector<std::vector<std::uint8_t>>& rows) {
  std::vector<std::uint8_t> out;
  std::vector<png_bytep> row_ptrs;
  for (auto& r : rows) row_ptrs.push_back(r.data());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    ADD_FAILURE() << "libpng could not write the test image";
    return {};
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, std::size_t n) {
        auto* o = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(p));
        o->insert(o->end(), data, data + n);
      },
      nullptr);
  png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), v.bit_depth, v.color_type, v.interlace,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!v.palette.empty()) png_set_PLTE(png, info, v.palette.data(), int(v.palette.size()));
  if (!v.trns.empty()) png_set_tRNS(png, info, v.trns.data(), int(v.trns.size()), nullptr);
  png_write_info(png, info);
  png_write_image(png, row_ptrs.data());  // all interlace passes
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return out;
}

std::uint8_t interlace_byte(const std::vector<std::uint8_t>& png) { return png.at(28); }

TEST(Png, Decodes16BitRgbRoundedTo8Bits) {
  const int w = 7, h = 5;
  const auto rgb = pattern(w, h, [](int x, int y, int c) { return 37 * x + 11 * y + 90 * c; });
  std::vector<std::vector<std::uint8_t>> rows(h);
  for (int y = 0; y < h; ++y)
    for (int i = 0; i < 3 * w; ++i) {
      // b·257 is exactly b/255 of full scale; within ±100 of it still rounds to b.
      const int b = rgb[std::size_t(y) * 3 * w + i];
      const int v = std::clamp(b * 257 + ((i * 53 + y * 17) % 201) - 100, 0, 65535);
      rows[y].push_back(std::uint8_t(v >> 8));
      rows[y].push_back(std::uint8_t(v & 0xff));
    }
  const auto png = write_with_libpng(w, h, variant(16, PNG_COLOR_TYPE_RGB), rows);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png[24], 16);  // bit depth in IHDR
  const RgbImage img = decode_png(png);
  EXPECT_EQ(img.width, w);
  EXPECT_EQ(img.height, h);
  EXPECT_EQ(img.rgb, rgb);
}

TEST(Png, DecodesPaletteImages) {
  const int w = 9, h = 6;
  std::vector<png_color> palette;
  for (int k = 0; k < 7; ++k)
    palette.push_back({png_byte(30 * k), png_byte(255 - 20 * k), png_byte((k * 97) % 256)});
  const auto index = [](int x, int y) { return (x + 2 * y) % 7; };
  const auto expected = pattern(w, h, [&](int x, int y, int c) {
    const png_color& p = palette[std::size_t(index(x, y))];
    return c == 0 ? p.red : c == 1 ? p.green : p.blue;
  });
  // 8-bit indices.
  std::vector<std::vector<std::uint8_t>> rows8(h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) rows8[y].push_back(std::uint8_t(index(x, y)));
  Variant v8 = variant(8, PNG_COLOR_TYPE_PALETTE);
  v8.palette = palette;
  const auto png8 = write_with_libpng(w, h, v8, rows8);
  ASSERT_FALSE(png8.empty());
  EXPECT_EQ(decode_png(png8).rgb, expected);
  // 4-bit indices, two per byte (high nibble first), with a tRNS chunk: alpha is dropped.
  std::vector<std::vector<std::uint8_t>> rows4(h, std::vector<std::uint8_t>((w + 1) / 2));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) rows4[y][x / 2] |= std::uint8_t(index(x, y) << (x % 2 ? 0 : 4));
  Variant v4 = variant(4, PNG_COLOR_TYPE_PALETTE);
  v4.palette = palette;
  v4.trns = {0, 128, 255};
  const auto png4 = write_with_libpng(w, h, v4, rows4);
  ASSERT_FALSE(png4.empty());
  EXPECT_EQ(png4[24], 4);
  EXPECT_EQ(decode_png(png4).rgb, expected);
}

TEST(Png, DecodesLowDepthGreyAndGreyAlpha) {
  const int w = 13, h = 3;  // 13 one-bit pixels: two bytes per row, the last one padded
  std::vector<std::vector<std::uint8_t>> rows1(h, std::vector<std::uint8_t>(2));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if ((x + y) % 3 == 0) rows1[y][x / 8] |= std::uint8_t(0x80 >> (x % 8));
  const auto png1 = write_with_libpng(w, h, variant(1, PNG_COLOR_TYPE_GRAY), rows1);
  ASSERT_FALSE(png1.empty());
  EXPECT_EQ(decode_png(png1).rgb, pattern(w, h, [](int x, int y, int) { return (x + y) % 3 == 0 ? 255 : 0; }));

  std::vector<std::vector<std::uint8_t>> rows_ga(h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      rows_ga[y].push_back(std::uint8_t(19 * x + 70 * y));
      rows_ga[y].push_back(std::uint8_t(255 - 9 * x));  // alpha, dropped
    }
  const auto png_ga = write_with_libpng(w, h, variant(8, PNG_COLOR_TYPE_GRAY_ALPHA), rows_ga);
  ASSERT_FALSE(png_ga.empty());
  EXPECT_EQ(decode_png(png_ga).rgb, pattern(w, h, [](int x, int y, int) { return 19 * x + 70 * y; }));
}

TEST(Png, DecodesInterlacedImages) {
  // Adam7 over sizes that leave some passes empty or partial.
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {5, 3}, {19, 11}, {64, 33}}) {
    const auto rgb = pattern(w, h, [](int x, int y, int c) { return 13 * x + 29 * y + 77 * c; });
    std::vector<std::vector<std::uint8_t>> rows(h), rows_rgba(h), rows_grey16(h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        for (int c = 0; c < 3; ++c) {
          rows[y].push_back(rgb[(std::size_t(y) * w + x) * 3 + c]);
          rows_rgba[y].push_back(rgb[(std::size_t(y) * w + x) * 3 + c]);
        }
        rows_rgba[y].push_back(std::uint8_t(x * 31));
        const int g = rgb[(std::size_t(y) * w + x) * 3];
        rows_grey16[y].push_back(std::uint8_t(g));  // g·257: exactly g after rounding
        rows_grey16[y].push_back(std::uint8_t(g));
      }
    const auto png = write_with_libpng(w, h, variant(8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_ADAM7), rows);
    const auto png_rgba =
        write_with_libpng(w, h, variant(8, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_ADAM7), rows_rgba);
    const auto png_grey16 =
        write_with_libpng(w, h, variant(16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_ADAM7), rows_grey16);
    ASSERT_FALSE(png.empty() || png_rgba.empty() || png_grey16.empty());
    EXPECT_EQ(interlace_byte(png), 1);
    const RgbImage img = decode_png(png);
    EXPECT_EQ(img.width, w);
    EXPECT_EQ(img.height, h);
    EXPECT_EQ(img.rgb, rgb) << w << "x" << h;
    EXPECT_EQ(decode_png(png_rgba).rgb, rgb) << w << "x" << h << " RGBA";
    EXPECT_EQ(decode_png(png_grey16).rgb,
              pattern(w, h, [&](int x, int y, int) { return rgb[(std::size_t(y) * w + x) * 3]; }))
        << w << "x" << h << " grey 16";
  }
}

}  // namespace
}  // namespace vbd::io
