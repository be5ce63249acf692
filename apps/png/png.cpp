// PNG writer and reader on libpng (see vbd_png/png.hpp).
//
// libpng reports an error through a callback that must not return: on_error copies the
// message into a fixed buffer and longjmps back to the setjmp at the top of the libpng-calling
// function (write_image, read_header, read_rows). Those functions hold only trivially
// destructible locals, since a longjmp past a C++ destructor is undefined; they return false,
// and their C++ callers throw InvalidInput with the message once the libpng structures are
// freed (Writer / Reader destructors). Warnings are never printed (the latest one is added to
// an error's message); benign errors and CRC errors in any chunk are made errors.
#include "vbd_png/png.hpp"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstring>
#include <fstream>

#include "vbd/core/error.hpp"
#include "vbd/io/input_file.hpp"

namespace vbd::io {

namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw InvalidInput(name + ": " + what);
}

// libpng's error message and its latest warning (which often says what an error means: the
// warnings "Image width is zero in IHDR" come before the error "Invalid IHDR data").
struct ErrorState {
  char message[256] = {};
  char warning[256] = {};

  std::string what() const {
    std::string out = message;
    if (warning[0] != '\0') out += std::string(" (libpng warned: ") + warning + ")";
    return out;
  }
};

[[noreturn]] void on_error(png_structp png, png_const_charp message) {
  auto* state = static_cast<ErrorState*>(png_get_error_ptr(png));
  if (state != nullptr) {
    std::strncpy(state->message, message != nullptr ? message : "libpng error",
                 sizeof state->message - 1);
  }
  png_longjmp(png, 1);
}

void on_warning(png_structp png, png_const_charp message) {
  auto* state = static_cast<ErrorState*>(png_get_error_ptr(png));
  if (state != nullptr && message != nullptr) {
    std::strncpy(state->warning, message, sizeof state->warning - 1);
  }
}

void check_image(const std::string& name, int width, int height, std::size_t bytes) {
  if (width < 1 || height < 1) {
    fail(name, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                   " must be at least 1x1");
  }
  const std::uint64_t pixels = std::uint64_t(width) * std::uint64_t(height);
  if (pixels > max_png_pixels) {
    fail(name, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                   " exceeds " + std::to_string(max_png_pixels) + " pixels");
  }
  if (bytes != 3 * pixels) {
    fail(name, std::to_string(bytes) + " RGB bytes given, expected 3*" + std::to_string(width) +
                   "*" + std::to_string(height) + " = " + std::to_string(3 * pixels));
  }
}

// ---- writing ---------------------------------------------------------------------------------

struct MemoryOutput {
  std::vector<std::uint8_t>* bytes = nullptr;
};

void write_bytes(png_structp png, png_bytep data, std::size_t n) {
  auto* out = static_cast<MemoryOutput*>(png_get_io_ptr(png));
  bool ok = true;
  try {
    out->bytes->insert(out->bytes->end(), data, data + n);
  } catch (...) {  // no exception may cross libpng's C frames
    ok = false;
  }
  if (!ok) png_error(png, "out of memory");
}

void flush_bytes(png_structp) {}

struct Writer {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ErrorState error;
  MemoryOutput output;
  Writer() = default;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer() { png_destroy_write_struct(&png, &info); }
};

bool write_image(Writer& w, int width, int height, const std::uint8_t* rgb) {
  if (setjmp(png_jmpbuf(w.png))) return false;
  png_set_write_fn(w.png, &w.output, write_bytes, flush_bytes);
  png_set_IHDR(w.png, w.info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(w.png, w.info);
  const std::size_t stride = 3 * static_cast<std::size_t>(width);
  for (int y = 0; y < height; ++y) png_write_row(w.png, rgb + static_cast<std::size_t>(y) * stride);
  png_write_end(w.png, nullptr);
  return true;
}

std::vector<std::uint8_t> encode_checked(const std::string& name, int width, int height,
                                         std::span<const std::uint8_t> rgb) {
  std::vector<std::uint8_t> bytes;
  Writer w;
  w.output.bytes = &bytes;
  w.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &w.error, on_error, on_warning);
  if (w.png == nullptr) fail(name, "libpng: cannot create a write structure");
  w.info = png_create_info_struct(w.png);
  if (w.info == nullptr) fail(name, "libpng: cannot create an info structure");
  if (!write_image(w, width, height, rgb.data())) fail(name, "libpng: " + w.error.what());
  return bytes;
}

// ---- reading ---------------------------------------------------------------------------------

struct MemoryInput {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::size_t at = 0;
};

void read_bytes(png_structp png, png_bytep out, std::size_t n) {
  auto* in = static_cast<MemoryInput*>(png_get_io_ptr(png));
  if (n > in->size - in->at) png_error(png, "file is truncated (it ends before the IEND chunk)");
  std::memcpy(out, in->data + in->at, n);
  in->at += n;
}

struct Reader {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ErrorState error;
  MemoryInput input;
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  std::size_t rowbytes = 0;
  Reader() = default;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  ~Reader() { png_destroy_read_struct(&png, &info, nullptr); }
};

// Reads the chunks up to the first IDAT and sets up the transforms to 8-bit RGB.
bool read_header(Reader& r) {
  if (setjmp(png_jmpbuf(r.png))) return false;
  png_set_read_fn(r.png, &r.input, read_bytes);
  // The size is checked against max_png_pixels by the caller, not by libpng's 1e6 per side.
  png_set_user_limits(r.png, PNG_UINT_31_MAX, PNG_UINT_31_MAX);
  png_set_benign_errors(r.png, 0);  // e.g. a zlib Adler-32 mismatch: an error, not a warning
  png_set_crc_action(r.png, PNG_CRC_ERROR_QUIT, PNG_CRC_ERROR_QUIT);
  png_read_info(r.png, r.info);
  const int bit_depth = png_get_bit_depth(r.png, r.info);
  const int color_type = png_get_color_type(r.png, r.info);
  if (bit_depth == 16) png_set_scale_16(r.png);  // rounded to 8 bits
  png_set_expand(r.png);                         // palette to RGB, 1/2/4-bit grey to 8, tRNS to alpha
  png_set_strip_alpha(r.png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA) {
    png_set_gray_to_rgb(r.png);
  }
  png_set_interlace_handling(r.png);
  png_read_update_info(r.png, r.info);
  r.width = png_get_image_width(r.png, r.info);
  r.height = png_get_image_height(r.png, r.info);
  r.rowbytes = png_get_rowbytes(r.png, r.info);
  return true;
}

// Reads the image (all interlace passes) and the chunks after it up to IEND.
bool read_rows(Reader& r, png_bytepp rows) {
  if (setjmp(png_jmpbuf(r.png))) return false;
  png_read_image(r.png, rows);
  png_read_end(r.png, nullptr);
  return true;
}

}  // namespace

std::vector<std::uint8_t> encode_png(int width, int height, std::span<const std::uint8_t> rgb) {
  check_image("<memory>", width, height, rgb.size());
  return encode_checked("<memory>", width, height, rgb);
}

void write_png(const std::string& path, int width, int height, std::span<const std::uint8_t> rgb) {
  check_image(path, width, height, rgb.size());
  const std::vector<std::uint8_t> bytes = encode_checked(path, width, height, rgb);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, std::string("cannot open for writing (") + std::strerror(errno) + ")");
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) fail(path, "write failed");
}

RgbImage decode_png(std::span<const std::uint8_t> bytes, const std::string& name) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) {
    fail(name, "not a PNG file (bad signature)");
  }
  Reader r;
  r.input.data = bytes.data();
  r.input.size = bytes.size();
  r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &r.error, on_error, on_warning);
  if (r.png == nullptr) fail(name, "libpng: cannot create a read structure");
  r.info = png_create_info_struct(r.png);
  if (r.info == nullptr) fail(name, "libpng: cannot create an info structure");
  if (!read_header(r)) fail(name, r.error.what());
  if (r.width == 0 || r.height == 0 || std::uint64_t{r.width} * r.height > max_png_pixels) {
    fail(name, "unsupported image size " + std::to_string(r.width) + "x" + std::to_string(r.height));
  }
  const std::size_t stride = 3 * std::size_t{r.width};
  if (r.rowbytes != stride) {
    fail(name, "libpng decodes " + std::to_string(r.rowbytes) + " bytes per row, expected " +
                   std::to_string(stride));
  }
  RgbImage image;
  image.width = static_cast<int>(r.width);
  image.height = static_cast<int>(r.height);
  image.rgb.resize(stride * r.height);
  std::vector<png_bytep> rows(r.height);
  for (std::size_t y = 0; y < rows.size(); ++y) rows[y] = image.rgb.data() + y * stride;
  if (!read_rows(r, rows.data())) fail(name, r.error.what());
  return image;
}

RgbImage read_png(const std::string& path) {
  // Regular files only, at most 256 MiB (read_input_file checks before reading).
  const std::string text = read_input_file(path, std::uintmax_t(256) << 20, "a PNG file");
  return decode_png(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), path);
}

}  // namespace vbd::io
