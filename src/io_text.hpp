// Private helpers shared by the mesh readers and writers (src/io_*.cpp): line and token
// scanning over an in-memory file with line numbers, strict number parsing, error messages of
// the form "<name>:<line>: <what>", and exact (shortest round-trip) number formatting.
// Not installed; nothing here is part of the public API.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vbd/core/types.hpp"
#include "vbd/io/input_file.hpp"
#include "vbd/io/surface_io.hpp"
#include "vbd/io/tet_io.hpp"
#include "vbd/mesh/mesh.hpp"

namespace vbd::detail::io {

// Throws InvalidInput("<name>:<line>: <what>"), or "<name>: <what>" when line is 0.
[[noreturn]] void fail_at(std::string_view name, std::size_t line, const std::string& what);
[[noreturn]] inline void fail(std::string_view name, const std::string& what) {
  fail_at(name, 0, what);
}

// A token as it appears in a message: quoted, at most 40 characters, bytes that are not
// printable ASCII escaped as \xHH (binary garbage must not garble a terminal).
std::string quote(std::string_view token);

// Largest mesh file the readers take (bytes); a text mesh of this size holds millions of
// elements, more than a scene may hold (see the scene caps).
inline constexpr std::uintmax_t MAX_MESH_FILE_BYTES = max_mesh_file_bytes;

// The whole file, read in binary mode. Only a regular file is read (a symbolic link to one is
// followed): a FIFO, a device or a directory is refused without being opened (a FIFO would
// block, /dev/zero never ends), and a file of more than `max_bytes` is refused before it is
// read. InvalidInput naming the path and what was expected.
std::string read_file(const std::filesystem::path& path,
                      std::uintmax_t max_bytes = MAX_MESH_FILE_BYTES,
                      const char* kind = "a mesh file");

// "a directory", "a FIFO (named pipe)", "a character device", ... for messages.
std::string file_kind(const std::filesystem::file_status& st);

// Writes `content` to `path` (binary mode, replacing the file). InvalidInput when the file
// cannot be opened, std::runtime_error when writing fails.
void write_file(const std::filesystem::path& path, std::string_view content);

// Writes `content` to a stream; std::runtime_error when the stream fails.
void write_stream(std::ostream& out, std::string_view content);

// Lowercase ASCII copy.
std::string lower(std::string_view s);
bool iequals(std::string_view a, std::string_view b);

// Strict parsers: the whole token must be the number (an optional leading '+' is accepted).
// They return false on malformed input or overflow; no exceptions, no locale.
bool parse_int(std::string_view token, std::int64_t& out);
// Accepts what strtod accepts in the C locale except hexadecimal floats; rejects numbers
// that overflow a double. "nan" and "inf" parse (the caller checks finiteness to say why).
bool parse_double(std::string_view token, double& out);
// Why `what` `token` failed parse_double: "<what> '<token>' is not a number" or "... is out
// of the range of a double".
std::string bad_number(const char* what, std::string_view token);

// Splits on blanks (space, tab, \r, \v, \f) into `out` (cleared first, capacity reused).
void split(std::string_view line, std::vector<std::string_view>& out);

// Iterates the lines of an in-memory file. Line numbers are 1-based; a final line without a
// newline counts; the trailing '\r' of CRLF files is part of the blanks split() removes.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : m_text(text) {}
  // The next line without its '\n'. False at the end of the text.
  bool next(std::string_view& line);
  // Number of the line last returned by next() (0 before the first call).
  std::size_t line_number() const { return m_line; }
  // Bytes after the line last returned (an upper bound for what the rest of the file holds).
  std::size_t remaining_bytes() const { return m_text.size() - m_pos; }

 private:
  std::string_view m_text;
  std::size_t m_pos = 0;
  std::size_t m_line = 0;
};

// A line reader that splits every line into tokens and skips blank lines (and, when
// `comment` is not '\0', everything from that character to the end of the line).
class TokenLines {
 public:
  TokenLines(std::string_view text, std::string_view name, char comment = '\0')
      : m_reader(text), m_name(name), m_comment(comment) {}
  // Reads the next non-blank line into tokens(). False at the end of the text.
  bool next();
  // Like next(), but an end of file is an error: "<name>:<line>: unexpected end of file,
  // expected <what>".
  void expect_next(const std::string& what);
  const std::vector<std::string_view>& tokens() const { return m_tokens; }
  std::string_view line() const { return m_line; }
  std::size_t line_number() const { return m_reader.line_number(); }
  std::size_t remaining_bytes() const { return m_reader.remaining_bytes(); }
  std::string_view name() const { return m_name; }

  [[noreturn]] void fail(const std::string& what) const { fail_at(m_name, line_number(), what); }
  // Token `i` of the current line parsed as an integer / a finite double / a count; the
  // message says which `what` (e.g. "node tag", "coordinate") was malformed.
  std::int64_t integer(std::size_t i, const char* what) const;
  double real(std::size_t i, const char* what) const;
  // A non-negative count of records, at most what the rest of the file can hold (a record
  // takes at least 2 bytes) and what an Index can address.
  std::size_t count(std::size_t i, const char* what) const;

 private:
  LineReader m_reader;
  std::string_view m_name;
  char m_comment;
  std::string_view m_line;
  std::vector<std::string_view> m_tokens;
};

// Checks a count `n` of records against what the remaining `remaining` bytes can hold (a
// record, a token and its separator, takes at least 2 bytes; the last one may lack its
// newline) and against the Index range. Throws "<name>:<line>: <what> <n> cannot fit ...".
void check_count(std::string_view name, std::size_t line, std::uint64_t n, const char* what,
                 std::size_t remaining);

// What to reserve for `n` records of at least `min_bytes` bytes each when `remaining` bytes
// are left: never more than the file can hold, so an untrusted count cannot make a reader
// allocate much more than the file's size.
inline std::size_t reserve_bound(std::size_t n, std::size_t remaining, std::size_t min_bytes) {
  const std::size_t most = (remaining + 1) / min_bytes;
  return n < most ? n : most;
}

// Appends the shortest decimal form that reads back as exactly `v` (std::to_chars).
void append_double(std::string& out, double v);
void append_int(std::string& out, std::int64_t v);
// "x y z" with shortest round-trip doubles.
void append_vec3(std::string& out, const Vec3d& x);

// A vertex table whose entries are looked up by an arbitrary 64-bit tag (Gmsh node tags,
// which need not be contiguous). Built once from (tag, index) pairs; dense when the tags span
// a range not much larger than their count, sorted pairs with binary search otherwise, so the
// memory never depends on the tag values alone.
class TagMap {
 public:
  // tags[i] is the tag of vertex i; lines[i] the line it was defined on (for the duplicate
  // message). Throws "<name>:<line>: duplicate node tag T (first defined on line L)".
  void build(std::span<const std::int64_t> tags, std::span<const std::size_t> lines,
             std::string_view name);
  // The vertex index of `tag`, or -1 when no vertex has it.
  Index find(std::int64_t tag) const;

 private:
  std::int64_t m_min = 0;
  std::vector<Index> m_dense;                            // tag - m_min -> index or -1
  std::vector<std::pair<std::int64_t, Index>> m_sorted;  // when sparse
  bool m_is_dense = true;
};

// ---- Tet assembly shared by the tet readers ----------------------------------------------

// Appends tet `v` (indices into mesh.X, already range-checked) after checking it: a repeated
// vertex or a degenerate shape is an error "<name>:<line>: <kind> <id> ..." (which element,
// e.g. "element 12"); a negatively oriented tet gets its last two vertices swapped
// and is counted in info.reoriented_tets. The degeneracy test is validate()'s, so the result
// always passes validate().
void add_tet(TetMesh& mesh, std::array<Index, 4> v, std::string_view name, std::size_t line,
             const char* kind, std::int64_t id, TetReadInfo& info);

// After the last tet: a mesh without tets is an error "<name>:<end_line>: ..." (naming how
// many elements were skipped); counts the vertices no tet uses.
void finish_tet_mesh(const TetMesh& mesh, std::string_view name, std::size_t end_line,
                     TetReadInfo& info);

// ---- Surface assembly shared by the surface readers ---------------------------------------

// x' = A · [x; 1] with A a 3×4 row-major affine map.
struct Affine {
  double a[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
  Vec3d apply(const Vec3d& x) const {
    Vec3d y;
    for (int r = 0; r < 3; ++r) y[r] = a[r][0] * x[0] + a[r][1] * x[1] + a[r][2] * x[2] + a[r][3];
    return y;
  }
  // Determinant of the linear part; < 0: the map mirrors, so windings must be flipped.
  double det() const;
  // this ∘ b: the map that applies b, then this.
  Affine after(const Affine& b) const;
};

// The map of options.scale and options.transform, after checking the options (finite, scale
// not 0, affine transform with last row 0 0 0 1, not singular, weld_tolerance >= 0 and only
// with weld). Throws InvalidInput "<name>: ..." naming the bad option.
Affine options_affine(const SurfaceReadOptions& options, std::string_view name);

// Welds (options.weld / weld_tolerance), drops triangles that became degenerate, checks the
// coordinates are finite and that there is at least one triangle (else an error at
// `end_line`, 0 for none). X and tris are consumed.
TriMesh finish_surface(std::vector<Vec3d> X, std::vector<std::array<Index, 3>> tris,
                       const SurfaceReadOptions& options, SurfaceReadInfo& info,
                       std::string_view name, std::size_t end_line = 0);

}  // namespace vbd::detail::io
