// PNG writer and reader (see include/vbd/io/png.hpp). Formats: PNG (W3C PNG 2nd ed.), zlib
// (RFC 1950), deflate (RFC 1951).
#include "vbd/io/png.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <string_view>

#include "vbd/core/error.hpp"
#include "vbd/io/input_file.hpp"

namespace vbd::io {

namespace {

constexpr std::array<std::uint8_t, 8> PNG_SIGNATURE = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

// Largest image either direction handles: keeps 3·w·h + h far from size_t / int limits and
// a corrupt header from asking for gigabytes.
constexpr std::uint64_t MAX_PIXELS = std::uint64_t{1} << 28;

// Deflate tables (RFC 1951 §3.2.5): length symbols 257..285 and distance symbols 0..29.
constexpr std::array<std::uint16_t, 29> LENGTH_BASE = {3,  4,  5,  6,  7,  8,  9,  10,  11,  13,
                                                       15, 17, 19, 23, 27, 31, 35, 43,  51,  59,
                                                       67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr std::array<std::uint8_t, 29> LENGTH_EXTRA = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                                       2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr std::array<std::uint16_t, 30> DIST_BASE = {
    1,   2,   3,   4,   5,   7,    9,    13,   17,   25,   33,   49,   65,    97,    129,
    193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
constexpr std::array<std::uint8_t, 30> DIST_EXTRA = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                                     6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

constexpr std::size_t WINDOW = 32768;
constexpr std::size_t MIN_MATCH = 3;
constexpr std::size_t MAX_MATCH = 258;

const std::array<std::uint32_t, 256>& crc_table() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xedb88320U ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  return table;
}

std::uint32_t crc_update(std::uint32_t crc, std::span<const std::uint8_t> bytes) {
  const auto& t = crc_table();
  for (const std::uint8_t b : bytes) crc = t[(crc ^ b) & 0xffU] ^ (crc >> 8);
  return crc;
}

void put_be32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 24));
  out.push_back(static_cast<std::uint8_t>(v >> 16));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}

std::uint32_t get_be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

void put_chunk(std::vector<std::uint8_t>& out, std::string_view type,
               std::span<const std::uint8_t> data) {
  put_be32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t type_at = out.size();
  for (const char c : type) out.push_back(static_cast<std::uint8_t>(c));
  out.insert(out.end(), data.begin(), data.end());
  const std::span<const std::uint8_t> covered(out.data() + type_at, out.size() - type_at);
  put_be32(out, crc_update(0xffffffffU, covered) ^ 0xffffffffU);
}

// ---------------------------------------------------------------------------------------------
// Deflate encoder.

// Deflate packs bits from the least significant end of each byte.
class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>& out) : m_out(out) {}

  void bits(std::uint32_t value, int count) {
    m_acc |= std::uint64_t{value} << m_count;
    m_count += count;
    while (m_count >= 8) {
      m_out.push_back(static_cast<std::uint8_t>(m_acc));
      m_acc >>= 8;
      m_count -= 8;
    }
  }

  // Huffman codes are defined most significant bit first.
  void code(std::uint32_t code, int length) {
    std::uint32_t reversed = 0;
    for (int i = 0; i < length; ++i) reversed |= ((code >> i) & 1U) << (length - 1 - i);
    bits(reversed, length);
  }

  void align() {
    if (m_count > 0) bits(0, 8 - m_count);
  }

 private:
  std::vector<std::uint8_t>& m_out;
  std::uint64_t m_acc = 0;
  int m_count = 0;
};

// Fixed literal/length code (RFC 1951 §3.2.6).
void fixed_symbol(BitWriter& w, unsigned symbol) {
  if (symbol < 144) {
    w.code(0x30 + symbol, 8);
  } else if (symbol < 256) {
    w.code(0x190 + (symbol - 144), 9);
  } else if (symbol < 280) {
    w.code(symbol - 256, 7);
  } else {
    w.code(0xc0 + (symbol - 280), 8);
  }
}

void fixed_match(BitWriter& w, std::size_t length, std::size_t distance) {
  const auto li = static_cast<std::size_t>(
      std::upper_bound(LENGTH_BASE.begin(), LENGTH_BASE.end(), length) - LENGTH_BASE.begin() - 1);
  fixed_symbol(w, static_cast<unsigned>(257 + li));
  w.bits(static_cast<std::uint32_t>(length - LENGTH_BASE[li]), LENGTH_EXTRA[li]);
  const auto di = static_cast<std::size_t>(
      std::upper_bound(DIST_BASE.begin(), DIST_BASE.end(), distance) - DIST_BASE.begin() - 1);
  w.code(static_cast<std::uint32_t>(di), 5);
  w.bits(static_cast<std::uint32_t>(distance - DIST_BASE[di]), DIST_EXTRA[di]);
}

// One final fixed-Huffman block: greedy LZ77 with hash chains over the last 32 KiB.
void deflate_fixed(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out) {
  constexpr std::size_t HASH_BITS = 15;
  constexpr int MAX_CHAIN = 48;
  std::vector<std::int64_t> head(std::size_t{1} << HASH_BITS, -1);
  std::vector<std::int64_t> prev(WINDOW, -1);
  const std::size_t n = in.size();
  auto hash = [&](std::size_t i) {
    const std::uint32_t v = (std::uint32_t{in[i]} << 16) | (std::uint32_t{in[i + 1]} << 8) | in[i + 2];
    return static_cast<std::size_t>((v * 2654435761U) >> (32 - HASH_BITS));
  };
  auto insert = [&](std::size_t i) {
    if (i + MIN_MATCH > n) return;
    const std::size_t h = hash(i);
    prev[i % WINDOW] = head[h];
    head[h] = static_cast<std::int64_t>(i);
  };

  BitWriter w(out);
  w.bits(1, 1);  // BFINAL
  w.bits(1, 2);  // BTYPE = 01, fixed Huffman
  std::size_t i = 0;
  while (i < n) {
    std::size_t best_len = 0;
    std::size_t best_dist = 0;
    if (i + MIN_MATCH <= n) {
      const std::size_t limit = std::min(MAX_MATCH, n - i);
      std::int64_t cand = head[hash(i)];
      for (int chain = 0; chain < MAX_CHAIN && cand >= 0; ++chain) {
        const auto c = static_cast<std::size_t>(cand);
        if (i - c > WINDOW) break;
        std::size_t len = 0;
        while (len < limit && in[c + len] == in[i + len]) ++len;
        if (len > best_len) {
          best_len = len;
          best_dist = i - c;
          if (len == limit) break;
        }
        const std::int64_t next = prev[c % WINDOW];
        if (next >= cand) break;  // a slot reused by a newer position: end of this chain
        cand = next;
      }
    }
    if (best_len >= MIN_MATCH) {
      fixed_match(w, best_len, best_dist);
      for (std::size_t k = 0; k < best_len; ++k) insert(i + k);
      i += best_len;
    } else {
      fixed_symbol(w, in[i]);
      insert(i);
      ++i;
    }
  }
  fixed_symbol(w, 256);  // end of block
  w.align();
}

void deflate_stored(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out) {
  std::size_t at = 0;
  do {
    const std::size_t len = std::min<std::size_t>(65535, in.size() - at);
    const bool last = at + len == in.size();
    out.push_back(last ? 1 : 0);  // BFINAL, BTYPE = 00, then aligned
    out.push_back(static_cast<std::uint8_t>(len));
    out.push_back(static_cast<std::uint8_t>(len >> 8));
    out.push_back(static_cast<std::uint8_t>(~len));
    out.push_back(static_cast<std::uint8_t>(~len >> 8));
    out.insert(out.end(), in.begin() + static_cast<std::ptrdiff_t>(at),
               in.begin() + static_cast<std::ptrdiff_t>(at + len));
    at += len;
  } while (at < in.size());
}

std::vector<std::uint8_t> zlib_compress(std::span<const std::uint8_t> in) {
  std::vector<std::uint8_t> out = {0x78, 0x01};  // deflate, 32 KiB window, (CMF·256+FLG) % 31 == 0
  deflate_fixed(in, out);
  const std::size_t stored_size = in.size() + 5 * (in.size() / 65535 + 1);
  if (out.size() - 2 > stored_size) {
    out.resize(2);
    deflate_stored(in, out);
  }
  put_be32(out, adler32(in));
  return out;
}

std::uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a);
  const int pb = std::abs(p - b);
  const int pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return static_cast<std::uint8_t>(a);
  if (pb <= pc) return static_cast<std::uint8_t>(b);
  return static_cast<std::uint8_t>(c);
}

// The predictor of filter type `type` for byte i of a row (bpp bytes per pixel).
std::uint8_t predict(int type, const std::uint8_t* row, const std::uint8_t* up, std::size_t i,
                     std::size_t bpp) {
  const int a = i >= bpp ? row[i - bpp] : 0;
  const int b = up ? up[i] : 0;
  const int c = (i >= bpp && up) ? up[i - bpp] : 0;
  switch (type) {
    case 1: return static_cast<std::uint8_t>(a);
    case 2: return static_cast<std::uint8_t>(b);
    case 3: return static_cast<std::uint8_t>((a + b) / 2);
    case 4: return paeth(a, b, c);
    default: return 0;
  }
}

void check_image(const std::string& name, int width, int height, std::size_t bytes) {
  if (width < 1 || height < 1) {
    throw InvalidInput(name + ": image size " + std::to_string(width) + "x" +
                       std::to_string(height) + " must be at least 1x1");
  }
  const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);
  if (pixels > MAX_PIXELS) {
    throw InvalidInput(name + ": image size " + std::to_string(width) + "x" +
                       std::to_string(height) + " exceeds " + std::to_string(MAX_PIXELS) +
                       " pixels");
  }
  if (bytes != 3 * pixels) {
    throw InvalidInput(name + ": " + std::to_string(bytes) + " RGB bytes given, expected 3*" +
                       std::to_string(width) + "*" + std::to_string(height) + " = " +
                       std::to_string(3 * pixels));
  }
}

std::vector<std::uint8_t> encode_checked(int width, int height,
                                         std::span<const std::uint8_t> rgb) {
  const auto w = static_cast<std::size_t>(width);
  const auto h = static_cast<std::size_t>(height);
  const std::size_t stride = 3 * w;
  std::vector<std::uint8_t> filtered;
  filtered.reserve(h * (stride + 1));
  std::vector<std::uint8_t> candidate(stride);
  std::vector<std::uint8_t> best(stride);
  for (std::size_t y = 0; y < h; ++y) {
    const std::uint8_t* row = rgb.data() + y * stride;
    const std::uint8_t* up = y > 0 ? row - stride : nullptr;
    long best_cost = std::numeric_limits<long>::max();
    int best_type = 0;
    for (int type = 0; type <= 4; ++type) {
      long cost = 0;
      for (std::size_t i = 0; i < stride; ++i) {
        candidate[i] = static_cast<std::uint8_t>(row[i] - predict(type, row, up, i, 3));
        cost += std::abs(static_cast<int>(static_cast<std::int8_t>(candidate[i])));
      }
      if (cost < best_cost) {
        best_cost = cost;
        best_type = type;
        best.swap(candidate);
      }
    }
    filtered.push_back(static_cast<std::uint8_t>(best_type));
    filtered.insert(filtered.end(), best.begin(), best.end());
  }

  std::vector<std::uint8_t> out(PNG_SIGNATURE.begin(), PNG_SIGNATURE.end());
  std::vector<std::uint8_t> ihdr;
  put_be32(ihdr, static_cast<std::uint32_t>(width));
  put_be32(ihdr, static_cast<std::uint32_t>(height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8-bit, RGB, deflate, adaptive filters, no interlace
  put_chunk(out, "IHDR", ihdr);
  put_chunk(out, "IDAT", zlib_compress(filtered));
  put_chunk(out, "IEND", {});
  return out;
}

// ---------------------------------------------------------------------------------------------
// Inflate (RFC 1951 §3.2): canonical Huffman codes decoded a bit at a time.

class Inflater {
 public:
  Inflater(std::span<const std::uint8_t> in, std::size_t expected, const std::string& name)
      : m_in(in), m_expected(expected), m_name(name) {
    m_out.reserve(expected);
  }

  std::vector<std::uint8_t> run() {
    bool last = false;
    while (!last) {
      last = bits(1) != 0;
      const std::uint32_t type = bits(2);
      if (type == 0) {
        stored();
      } else if (type == 1) {
        fixed();
      } else if (type == 2) {
        dynamic();
      } else {
        fail("deflate block type 3 is reserved");
      }
    }
    return std::move(m_out);
  }

  // Bytes consumed, the last partial byte included.
  std::size_t consumed() const { return m_pos; }

 private:
  struct Huffman {
    std::array<std::uint16_t, 16> count{};
    std::vector<std::uint16_t> symbol;
  };

  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInput(m_name + ": corrupt image data: " + what);
  }

  std::uint32_t bits(int need) {
    while (m_count < need) {
      if (m_pos >= m_in.size()) fail("deflate stream ends early");
      m_acc |= std::uint64_t{m_in[m_pos++]} << m_count;
      m_count += 8;
    }
    const auto v = static_cast<std::uint32_t>(m_acc & ((std::uint64_t{1} << need) - 1));
    m_acc >>= need;
    m_count -= need;
    return v;
  }

  void emit(std::uint8_t b) {
    if (m_out.size() >= m_expected) fail("more pixel data than the header's size");
    m_out.push_back(b);
  }

  Huffman build(std::span<const std::uint8_t> lengths) const {
    Huffman h;
    h.symbol.resize(lengths.size());
    for (const std::uint8_t l : lengths) ++h.count[l];
    int left = 1;
    for (int len = 1; len < 16; ++len) {
      left = 2 * left - h.count[len];
      if (left < 0) fail("over-subscribed Huffman code");
    }
    std::array<std::uint16_t, 16> offset{};
    for (int len = 1; len < 15; ++len) offset[len + 1] = offset[len] + h.count[len];
    for (std::size_t s = 0; s < lengths.size(); ++s) {
      if (lengths[s] != 0) h.symbol[offset[lengths[s]]++] = static_cast<std::uint16_t>(s);
    }
    return h;
  }

  int decode(const Huffman& h) {
    int code = 0;
    int first = 0;
    int index = 0;
    for (int len = 1; len < 16; ++len) {
      code |= static_cast<int>(bits(1));
      const int count = h.count[len];
      if (code - first < count) return h.symbol[static_cast<std::size_t>(index + code - first)];
      index += count;
      first = (first + count) << 1;
      code <<= 1;
    }
    fail("invalid Huffman code");
  }

  void stored() {
    m_acc = 0;  // drop the rest of the current byte
    m_count = 0;
    if (m_pos + 4 > m_in.size()) fail("stored block header cut off");
    const unsigned len = m_in[m_pos] | (unsigned{m_in[m_pos + 1]} << 8);
    const unsigned nlen = m_in[m_pos + 2] | (unsigned{m_in[m_pos + 3]} << 8);
    m_pos += 4;
    if ((len ^ 0xffffU) != nlen) fail("stored block length check failed");
    if (m_pos + len > m_in.size()) fail("stored block cut off");
    for (unsigned k = 0; k < len; ++k) emit(m_in[m_pos + k]);
    m_pos += len;
  }

  void codes(const Huffman& lit, const Huffman& dist) {
    while (true) {
      const int symbol = decode(lit);
      if (symbol < 256) {
        emit(static_cast<std::uint8_t>(symbol));
      } else if (symbol == 256) {
        return;
      } else {
        const auto li = static_cast<std::size_t>(symbol - 257);
        if (li >= LENGTH_BASE.size()) fail("invalid length symbol");
        const std::size_t length = LENGTH_BASE[li] + bits(LENGTH_EXTRA[li]);
        const auto di = static_cast<std::size_t>(decode(dist));
        if (di >= DIST_BASE.size()) fail("invalid distance symbol");
        const std::size_t distance = DIST_BASE[di] + bits(DIST_EXTRA[di]);
        if (distance > m_out.size()) fail("distance reaches before the start");
        for (std::size_t k = 0; k < length; ++k) emit(m_out[m_out.size() - distance]);
      }
    }
  }

  void fixed() {
    if (!m_fixed_built) {
      std::array<std::uint8_t, 288> lit{};
      std::fill(lit.begin(), lit.begin() + 144, 8);
      std::fill(lit.begin() + 144, lit.begin() + 256, 9);
      std::fill(lit.begin() + 256, lit.begin() + 280, 7);
      std::fill(lit.begin() + 280, lit.end(), 8);
      std::array<std::uint8_t, 30> dist{};
      dist.fill(5);
      m_fixed_lit = build(lit);
      m_fixed_dist = build(dist);
      m_fixed_built = true;
    }
    codes(m_fixed_lit, m_fixed_dist);
  }

  void dynamic() {
    static constexpr std::array<std::uint8_t, 19> ORDER = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                                           11, 4,  12, 3, 13, 2, 14, 1, 15};
    const std::size_t nlit = bits(5) + 257;
    const std::size_t ndist = bits(5) + 1;
    const std::size_t nclen = bits(4) + 4;
    if (nlit > 286 || ndist > 30) fail("too many length or distance codes");
    std::array<std::uint8_t, 19> clen{};
    for (std::size_t k = 0; k < nclen; ++k) clen[ORDER[k]] = static_cast<std::uint8_t>(bits(3));
    const Huffman clen_code = build(clen);
    std::vector<std::uint8_t> lengths(nlit + ndist, 0);
    std::size_t k = 0;
    while (k < lengths.size()) {
      const int symbol = decode(clen_code);
      if (symbol < 16) {
        lengths[k++] = static_cast<std::uint8_t>(symbol);
        continue;
      }
      std::uint8_t value = 0;
      std::size_t repeat = 0;
      if (symbol == 16) {
        if (k == 0) fail("length repeat with no previous length");
        value = lengths[k - 1];
        repeat = 3 + bits(2);
      } else if (symbol == 17) {
        repeat = 3 + bits(3);
      } else {
        repeat = 11 + bits(7);
      }
      if (k + repeat > lengths.size()) fail("code lengths overrun");
      for (std::size_t r = 0; r < repeat; ++r) lengths[k++] = value;
    }
    if (lengths[256] == 0) fail("no end-of-block code");
    const Huffman lit = build(std::span<const std::uint8_t>(lengths.data(), nlit));
    const Huffman dist = build(std::span<const std::uint8_t>(lengths.data() + nlit, ndist));
    codes(lit, dist);
  }

  std::span<const std::uint8_t> m_in;
  std::size_t m_expected;
  const std::string& m_name;
  std::vector<std::uint8_t> m_out;
  std::size_t m_pos = 0;
  std::uint64_t m_acc = 0;
  int m_count = 0;
  bool m_fixed_built = false;
  Huffman m_fixed_lit;
  Huffman m_fixed_dist;
};

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  return crc_update(0xffffffffU, bytes) ^ 0xffffffffU;
}

std::uint32_t adler32(std::span<const std::uint8_t> bytes) {
  constexpr std::uint32_t MOD = 65521;
  std::uint32_t a = 1;
  std::uint32_t b = 0;
  std::size_t at = 0;
  while (at < bytes.size()) {
    // 5552 bytes is the most that cannot overflow 32 bits before the modulo (RFC 1950 zlib note).
    const std::size_t end = std::min(bytes.size(), at + 5552);
    for (; at < end; ++at) {
      a += bytes[at];
      b += a;
    }
    a %= MOD;
    b %= MOD;
  }
  return (b << 16) | a;
}

std::vector<std::uint8_t> encode_png(int width, int height, std::span<const std::uint8_t> rgb) {
  check_image("<memory>", width, height, rgb.size());
  return encode_checked(width, height, rgb);
}

void write_png(const std::string& path, int width, int height, std::span<const std::uint8_t> rgb) {
  check_image(path, width, height, rgb.size());
  const std::vector<std::uint8_t> bytes = encode_checked(width, height, rgb);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InvalidInput(path + ": cannot open for writing");
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw InvalidInput(path + ": write failed");
}

RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& name) {
  auto fail = [&](const std::string& what) -> void { throw InvalidInput(name + ": " + what); };
  if (bytes.size() < PNG_SIGNATURE.size() ||
      !std::equal(PNG_SIGNATURE.begin(), PNG_SIGNATURE.end(), bytes.begin())) {
    fail("not a PNG file (bad signature)");
  }
  std::size_t at = PNG_SIGNATURE.size();
  RgbImage image;
  int color_type = -1;
  std::vector<std::uint8_t> idat;
  bool ended = false;
  while (!ended) {
    if (at + 12 > bytes.size()) fail("file ends before the IEND chunk");
    const std::uint32_t len = get_be32(bytes.data() + at);
    const std::string type(reinterpret_cast<const char*>(bytes.data() + at + 4), 4);
    if (len > bytes.size() - at - 12) fail("chunk " + type + " runs past the end of the file");
    const std::span<const std::uint8_t> covered(bytes.data() + at + 4, len + 4);
    const std::uint32_t stored_crc = get_be32(bytes.data() + at + 8 + len);
    if (crc32(covered) != stored_crc) fail("CRC mismatch in chunk " + type);
    const std::uint8_t* data = bytes.data() + at + 8;
    at += 12 + std::size_t{len};
    if (color_type < 0 && type != "IHDR") fail("first chunk is " + type + ", expected IHDR");
    if (type == "IHDR") {
      if (color_type >= 0) fail("second IHDR chunk");
      if (len != 13) fail("IHDR chunk has " + std::to_string(len) + " bytes, expected 13");
      const std::uint32_t w = get_be32(data);
      const std::uint32_t h = get_be32(data + 4);
      if (w == 0 || h == 0 || w > 0x7fffffffU || h > 0x7fffffffU ||
          std::uint64_t{w} * h > MAX_PIXELS) {
        fail("unsupported image size " + std::to_string(w) + "x" + std::to_string(h));
      }
      if (data[8] != 8) fail("bit depth " + std::to_string(data[8]) + " (only 8 is supported)");
      color_type = data[9];
      if (color_type != 0 && color_type != 2 && color_type != 4 && color_type != 6) {
        fail("color type " + std::to_string(color_type) + " (supported: 0 grey, 2 RGB, 4, 6)");
      }
      if (data[10] != 0 || data[11] != 0) fail("unknown compression or filter method");
      if (data[12] != 0) fail("interlaced images are not supported");
      image.width = static_cast<int>(w);
      image.height = static_cast<int>(h);
    } else if (type == "IDAT") {
      idat.insert(idat.end(), data, data + len);
    } else if (type == "IEND") {
      ended = true;
    } else if (type[0] >= 'A' && type[0] <= 'Z') {
      fail("unsupported critical chunk " + type);
    }  // ancillary chunks are skipped
  }
  if (idat.empty()) fail("no IDAT chunk");

  const std::size_t channels = color_type == 0 ? 1 : color_type == 4 ? 2 : color_type == 2 ? 3 : 4;
  const auto w = static_cast<std::size_t>(image.width);
  const auto h = static_cast<std::size_t>(image.height);
  const std::size_t stride = channels * w;
  const std::size_t expected = h * (stride + 1);

  if (idat.size() < 6) fail("image data too short for a zlib stream");
  if ((idat[0] & 0x0fU) != 8 || ((unsigned{idat[0]} << 8) | idat[1]) % 31 != 0 || (idat[1] & 0x20U)) {
    fail("bad zlib header");
  }
  Inflater inflater(std::span<const std::uint8_t>(idat.data() + 2, idat.size() - 2), expected, name);
  const std::vector<std::uint8_t> raw = inflater.run();
  if (raw.size() != expected) {
    fail("image data holds " + std::to_string(raw.size()) + " bytes, expected " +
         std::to_string(expected));
  }
  const std::size_t adler_at = 2 + inflater.consumed();
  if (adler_at + 4 > idat.size()) fail("zlib Adler-32 checksum missing");
  if (get_be32(idat.data() + adler_at) != adler32(raw)) fail("zlib Adler-32 mismatch");

  std::vector<std::uint8_t> pixels(h * stride);
  for (std::size_t y = 0; y < h; ++y) {
    const int type = raw[y * (stride + 1)];
    if (type > 4) fail("row " + std::to_string(y) + ": unknown filter type " + std::to_string(type));
    const std::uint8_t* src = raw.data() + y * (stride + 1) + 1;
    std::uint8_t* row = pixels.data() + y * stride;
    const std::uint8_t* up = y > 0 ? row - stride : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      row[i] = static_cast<std::uint8_t>(src[i] + predict(type, row, up, i, channels));
    }
  }
  image.rgb.resize(3 * w * h);
  for (std::size_t p = 0; p < w * h; ++p) {
    for (std::size_t c = 0; c < 3; ++c) {
      image.rgb[3 * p + c] = pixels[p * channels + (channels >= 3 ? c : 0)];
    }
  }
  return image;
}

RgbImage read_png(const std::string& path) {
  // Regular files only, at most 256 MiB (read_input_file checks before reading).
  const std::string text = read_input_file(path, std::uintmax_t(256) << 20, "a PNG file");
  const std::vector<std::uint8_t> bytes(text.begin(), text.end());
  return decode_png(bytes, path);
}

}  // namespace vbd::io
