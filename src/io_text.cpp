// Text scanning, number parsing and formatting shared by the mesh readers and writers.
#include "io_text.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <ostream>
#include <stdexcept>
#include <system_error>

#include "vbd/core/error.hpp"
#include "vbd/core/printable.hpp"

#if !defined(_WIN32)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace vbd::detail::io {

void fail_at(std::string_view name, std::size_t line, const std::string& what) {
  std::string msg(name);
  if (line > 0) {
    msg += ':';
    msg += std::to_string(line);
  }
  msg += ": ";
  msg += what;
  throw InvalidInput(msg);
}

std::string quote(std::string_view token) {
  constexpr std::size_t MAX = 40;
  std::string out = "'";
  const std::size_t n = std::min(token.size(), MAX);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') out += static_cast<char>(c);
    else append_escaped_byte(out, c);  // the terminal-safe escape of vbd::printable
  }
  if (token.size() > MAX) out += "...";
  out += '\'';
  return out;
}

std::string read_file(const std::filesystem::path& path, std::uintmax_t max_bytes,
                      const char* kind) {
  const std::string name = path.string();
  // What the path is, before anything opens it: a FIFO is never opened (it would block), a
  // device or a directory is refused, and the size is checked against the cap before a byte
  // is read.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) {
    std::error_code link_ec;
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(path, link_ec)))
      fail(name, "cannot open file (a symbolic link to nothing)");
    fail(name, "cannot open file (no such file)");
  }
  if (!std::filesystem::is_regular_file(st)) fail(name, "is " + file_kind(st) + ", expected a regular file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) fail(name, "cannot read the file size (" + ec.message() + ")");
  if (size > max_bytes)
    fail(name, std::to_string(size) + " bytes, more than the limit of " +
                   std::to_string(max_bytes) + " bytes for " + kind);
#if defined(_WIN32)
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(name, std::string("cannot open file (") + std::strerror(errno) + ")");
  std::string content(static_cast<std::size_t>(size), '\0');
  in.read(content.data(), static_cast<std::streamsize>(size));
  content.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) fail(name, "read error");
#else
  // O_NONBLOCK: should the path have become a FIFO since the check, opening does not wait
  // for a writer; fstat then refuses it.
  const int fd = ::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) fail(name, std::string("cannot open file (") + std::strerror(errno) + ")");
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct ::stat sb {};
  if (::fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode))
    fail(name, "is no longer a regular file, expected a regular file");
  if (static_cast<std::uintmax_t>(sb.st_size) > max_bytes)
    fail(name, std::to_string(sb.st_size) + " bytes, more than the limit of " +
                   std::to_string(max_bytes) + " bytes for " + kind);
  std::string content(static_cast<std::size_t>(sb.st_size), '\0');
  std::size_t got = 0;
  while (got < content.size()) {
    const ::ssize_t n = ::read(fd, content.data() + got, content.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail(name, std::string("read error (") + std::strerror(errno) + ")");
    if (n == 0) break;  // the file shrank meanwhile
    got += static_cast<std::size_t>(n);
  }
  content.resize(got);
#endif
  return content;
}

}  // namespace vbd::detail::io

namespace vbd {
std::string read_input_file(const std::filesystem::path& path, std::uintmax_t max_bytes,
                            const char* kind) {
  return detail::io::read_file(path, max_bytes, kind);
}
}  // namespace vbd

namespace vbd::detail::io {

std::string file_kind(const std::filesystem::file_status& st) {
  using std::filesystem::file_type;
  switch (st.type()) {
    case file_type::regular: return "a regular file";
    case file_type::directory: return "a directory";
    case file_type::fifo: return "a FIFO (named pipe)";
    case file_type::socket: return "a socket";
    case file_type::character: return "a character device";
    case file_type::block: return "a block device";
    case file_type::symlink: return "a symbolic link";
    default: return "not a regular file";
  }
}

void write_file(const std::filesystem::path& path, std::string_view content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out)
    fail(path.string(), std::string("cannot open for writing (") + std::strerror(errno) + ")");
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

void write_stream(std::ostream& out, std::string_view content) {
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  if (!out) throw std::runtime_error("mesh writer: output stream failed");
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

bool parse_int(std::string_view token, std::int64_t& out) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  if (token.empty() || token[0] == '+') return false;
  const char* end = token.data() + token.size();
  const auto [p, ec] = std::from_chars(token.data(), end, out);
  return ec == std::errc() && p == end;
}

bool parse_double(std::string_view token, double& out) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  if (token.empty() || token[0] == '+') return false;
  const char* end = token.data() + token.size();
  // chars_format::general: no hexadecimal floats ("0x1p3" would stop at 'x').
  const auto [p, ec] = std::from_chars(token.data(), end, out, std::chars_format::general);
  return ec == std::errc() && p == end;
}

std::string bad_number(const char* what, std::string_view token) {
  std::string_view t = token;
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  double v = 0;
  const auto [p, ec] =
      std::from_chars(t.data(), t.data() + t.size(), v, std::chars_format::general);
  const bool range = ec == std::errc::result_out_of_range && p == t.data() + t.size();
  return std::string(what) + ' ' + quote(token) +
         (range ? " is out of the range of a double" : " is not a number");
}

namespace {
constexpr bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}
}  // namespace

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && is_blank(line[i])) ++i;
    if (i == n) break;
    const std::size_t start = i;
    while (i < n && !is_blank(line[i])) ++i;
    out.push_back(line.substr(start, i - start));
  }
}

bool LineReader::next(std::string_view& line) {
  if (m_pos >= m_text.size()) return false;
  const std::size_t nl = m_text.find('\n', m_pos);
  const std::size_t end = nl == std::string_view::npos ? m_text.size() : nl;
  line = m_text.substr(m_pos, end - m_pos);
  m_pos = nl == std::string_view::npos ? m_text.size() : nl + 1;
  ++m_line;
  return true;
}

bool TokenLines::next() {
  while (m_reader.next(m_line)) {
    std::string_view content = m_line;
    if (m_comment != '\0') {
      const std::size_t c = content.find(m_comment);
      if (c != std::string_view::npos) content = content.substr(0, c);
    }
    split(content, m_tokens);
    if (!m_tokens.empty()) return true;
  }
  m_tokens.clear();
  m_line = {};
  return false;
}

void TokenLines::expect_next(const std::string& what) {
  if (!next()) fail("unexpected end of file, expected " + what);
}

std::int64_t TokenLines::integer(std::size_t i, const char* what) const {
  if (i >= m_tokens.size()) fail(std::string("missing ") + what);
  std::int64_t v = 0;
  if (!parse_int(m_tokens[i], v))
    fail(std::string(what) + ' ' + quote(m_tokens[i]) + " is not an integer");
  return v;
}

double TokenLines::real(std::size_t i, const char* what) const {
  if (i >= m_tokens.size()) fail(std::string("missing ") + what);
  double v = 0;
  if (!parse_double(m_tokens[i], v)) fail(bad_number(what, m_tokens[i]));
  if (!std::isfinite(v)) fail(std::string(what) + ' ' + quote(m_tokens[i]) + " is not finite");
  return v;
}

std::size_t TokenLines::count(std::size_t i, const char* what) const {
  const std::int64_t v = integer(i, what);
  if (v < 0) fail(std::string(what) + ' ' + std::to_string(v) + " is negative");
  check_count(m_name, line_number(), static_cast<std::uint64_t>(v), what, remaining_bytes());
  return static_cast<std::size_t>(v);
}

void check_count(std::string_view name, std::size_t line, std::uint64_t n, const char* what,
                 std::size_t remaining) {
  constexpr auto MAX_INDEX = static_cast<std::uint64_t>(std::numeric_limits<Index>::max());
  if (n > MAX_INDEX)
    fail_at(name, line,
            std::string(what) + ' ' + std::to_string(n) + " is more than an Index can address (" +
                std::to_string(MAX_INDEX) + ")");
  if (n > (static_cast<std::uint64_t>(remaining) + 1) / 2)
    fail_at(name, line,
            std::string(what) + ' ' + std::to_string(n) + " cannot fit in the " +
                std::to_string(remaining) + " bytes left in the file (truncated file?)");
}

void append_double(std::string& out, double v) {
  char buf[32];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;  // 32 bytes always hold the shortest form of a double
  out.append(buf, p);
}

void append_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;
  out.append(buf, p);
}

void append_vec3(std::string& out, const Vec3d& x) {
  append_double(out, x[0]);
  out += ' ';
  append_double(out, x[1]);
  out += ' ';
  append_double(out, x[2]);
}

void TagMap::build(std::span<const std::int64_t> tags, std::span<const std::size_t> lines,
                   std::string_view name) {
  m_dense.clear();
  m_sorted.clear();
  if (tags.empty()) {
    m_is_dense = true;
    m_min = 0;
    return;
  }
  const auto [lo, hi] = std::minmax_element(tags.begin(), tags.end());
  m_min = *lo;
  // Span of the tags, computed without overflow (tags may be any int64).
  const auto span = static_cast<std::uint64_t>(*hi) - static_cast<std::uint64_t>(*lo);
  const std::uint64_t limit = 4 * static_cast<std::uint64_t>(tags.size()) + 1024;
  auto duplicate = [&](std::size_t first, std::size_t second) {
    fail_at(name, lines[second],
            "duplicate node tag " + std::to_string(tags[second]) + " (first defined on line " +
                std::to_string(lines[first]) + ")");
  };
  if (span < limit) {
    m_is_dense = true;
    m_dense.assign(static_cast<std::size_t>(span) + 1, -1);
    for (std::size_t i = 0; i < tags.size(); ++i) {
      Index& slot = m_dense[static_cast<std::size_t>(tags[i] - m_min)];
      if (slot >= 0) duplicate(static_cast<std::size_t>(slot), i);
      slot = static_cast<Index>(i);
    }
  } else {
    m_is_dense = false;
    m_sorted.reserve(tags.size());
    for (std::size_t i = 0; i < tags.size(); ++i)
      m_sorted.emplace_back(tags[i], static_cast<Index>(i));
    std::sort(m_sorted.begin(), m_sorted.end());
    for (std::size_t k = 1; k < m_sorted.size(); ++k)
      if (m_sorted[k].first == m_sorted[k - 1].first) {
        // Report the later definition (the sort is stable in index for equal tags).
        duplicate(static_cast<std::size_t>(m_sorted[k - 1].second),
                  static_cast<std::size_t>(m_sorted[k].second));
      }
  }
}

Index TagMap::find(std::int64_t tag) const {
  if (m_is_dense) {
    if (tag < m_min) return -1;
    const auto off = static_cast<std::uint64_t>(tag) - static_cast<std::uint64_t>(m_min);
    if (off >= m_dense.size()) return -1;
    return m_dense[static_cast<std::size_t>(off)];
  }
  const auto it =
      std::lower_bound(m_sorted.begin(), m_sorted.end(), std::pair<std::int64_t, Index>(tag, -1));
  if (it == m_sorted.end() || it->first != tag) return -1;
  return it->second;
}

}  // namespace vbd::detail::io
