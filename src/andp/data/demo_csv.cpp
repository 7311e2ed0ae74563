#include "andp/data/demo_csv.hpp"

#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string_view>
#include <utility>
#include <vector>

#include "andp/core/limits.hpp"
#include "andp/data/demo_text.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"

namespace andp {
namespace {

using detail::format_double;
using detail::samples_word;
using detail::set_name;

constexpr int kMaxImageColumns = 64;

constexpr std::string_view kImagePrefix = "image";

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

// The format has no quoting: a double quote, or a carriage return inside a line, cannot be written back.
bool has_quote_or_cr(std::string_view s) { return s.find_first_of("\"\r") != std::string_view::npos; }
constexpr const char* kNoQuoting = "contains a double quote or carriage return (the format has no quoting)";

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(trim(line.substr(start)));
      return out;
    }
    out.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

enum class ParseResult { kOk, kInvalid, kOutOfRange };

// Locale-independent and exact (std::from_chars); the whole field must be consumed. A leading '+' is
// accepted because many tools write one.
template <typename T>
ParseResult parse_number(std::string_view s, T& value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s.front() == '+') return ParseResult::kInvalid;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec == std::errc::result_out_of_range) return ParseResult::kOutOfRange;
  if (ec != std::errc() || ptr != s.data() + s.size()) return ParseResult::kInvalid;
  return ParseResult::kOk;
}

ParseResult parse_double(std::string_view s, double& value) { return parse_number(s, value); }
ParseResult parse_int(std::string_view s, int& value) { return parse_number(s, value); }

class CsvError {
 public:
  explicit CsvError(std::string path) : path_(std::move(path)) {}
  [[noreturn]] void at(int line, const std::string& msg) const {
    throw std::runtime_error(path_ + ":" + std::to_string(line) + ": " + msg);
  }
  [[noreturn]] void file(const std::string& msg) const { throw std::runtime_error(path_ + ": " + msg); }

 private:
  std::string path_;
};

// How a header column is used.
struct Column {
  enum Kind { kState, kImage, kExtraImage } kind;
  int index;  // row of x, or index into extra_images
};

// Accumulates the rows of the demo being read; states column-major so they map straight onto a d x T Mat.
struct DemoBuffer {
  int id = 0;
  int first_line = 0;
  int last_line = 0;
  std::vector<double> t;
  std::vector<double> x;
  std::vector<std::string> images;
  std::vector<std::vector<std::string>> extra;
};

// Reads the file's lines one by one (comments and blank lines left out): the header first, then the rows,
// each demo checked as its block ends.
class DemoCsvReader {
 public:
  explicit DemoCsvReader(const std::string& source) : err_(source) { set_.source = source; }

  void read_line(int line_no, std::string_view body) {
    const auto fields = split_fields(body);
    if (!have_header_) {
      read_header(line_no, body, fields);
      have_header_ = true;
    } else {
      read_row(line_no, fields);
    }
  }

  // The set, once the last line (`last_line_no`) is read.
  DemoSet finish(int last_line_no) {
    if (!have_header_) err_.file("missing header: the file holds only comments");
    if (!in_demo_) err_.at(last_line_no, "no data rows after the header");
    finish_demo();
    return std::move(set_);
  }

 private:
  void read_header(int line_no, std::string_view body, const std::vector<std::string_view>& fields) {
    int probe = 0;
    if (parse_int(fields[0], probe) == ParseResult::kOk)
      err_.at(line_no, "missing header: first line is data; expected a header 'demo,t,<state names...>'");
    if (fields.size() < 2 || fields[0] != "demo" || fields[1] != "t")
      err_.at(line_no, "wrong header '" + excerpt(std::string(body)) +
                           "': the first two columns must be named 'demo' and 't'");
    if (fields.size() > static_cast<size_t>(kMaxStateDim) + 2 + kMaxImageColumns)
      err_.at(line_no, "wrong header: " + std::to_string(fields.size()) + " columns; at most " +
                           std::to_string(kMaxStateDim) + " state columns (and " +
                           std::to_string(kMaxImageColumns) + " image columns) are supported");
    std::set<std::string_view> seen;
    for (size_t c = 2; c < fields.size(); ++c) {
      const std::string_view name = fields[c];
      if (name.empty()) err_.at(line_no, "wrong header: column " + std::to_string(c + 1) + " has no name");
      if (name == "demo" || name == "t" || !seen.insert(name).second)
        err_.at(line_no, "wrong header: column name '" + excerpt(std::string(name)) + "' appears twice");
      if (has_quote_or_cr(name))
        err_.at(line_no, "wrong header: column name '" + excerpt(std::string(name)) + "' " + kNoQuoting);
      add_column(name);
    }
    const int d = set_.state_dim();
    if (d == 0) err_.at(line_no, "wrong header: no state columns after 'demo,t'");
    if (d > kMaxStateDim)
      err_.at(line_no, "wrong header: " + std::to_string(d) + " state columns, above the limit of " +
                           std::to_string(kMaxStateDim));
  }

  void add_column(std::string_view name) {
    if (name == kImagePrefix) {
      set_.has_image_column = true;
      columns_.push_back({Column::kImage, 0});
    } else if (starts_with(name, kImagePrefix)) {
      columns_.push_back({Column::kExtraImage, static_cast<int>(set_.extra_image_names.size())});
      set_.extra_image_names.emplace_back(name);
    } else {
      columns_.push_back({Column::kState, set_.state_dim()});
      set_.state_names.emplace_back(name);
    }
  }

  void read_row(int line_no, const std::vector<std::string_view>& fields) {
    const size_t ncols = columns_.size() + 2;
    if (fields.size() != ncols)
      err_.at(line_no,
              "expected " + std::to_string(ncols) + " columns, found " + std::to_string(fields.size()));
    const int id = demo_id(line_no, fields[0]);
    if (!in_demo_ || id != cur_.id) start_demo(line_no, id);
    cur_.last_line = line_no;

    const double t = number(line_no, fields, 1, "t");
    if (!cur_.t.empty() && !(t > cur_.t.back()))
      err_.at(line_no, "time " + excerpt(std::string(fields[1])) + " is not greater than the previous time " +
                           format_double(cur_.t.back()) + " of demo " + std::to_string(id) +
                           " (time must increase strictly within a demo)");
    cur_.t.push_back(t);
    const size_t base = cur_.x.size();
    cur_.x.resize(base + set_.state_dim());
    for (size_t c = 2; c < ncols; ++c) {
      const Column& col = columns_[c - 2];
      if (col.kind == Column::kState)
        cur_.x[base + col.index] = number(line_no, fields, c, set_.state_names[col.index]);
      else
        read_image_field(line_no, fields, c, col);
    }
  }

  int demo_id(int line_no, std::string_view field) const {
    int id = 0;
    switch (parse_int(field, id)) {
      case ParseResult::kOk:
        return id;
      case ParseResult::kOutOfRange:
        err_.at(line_no, "field 1 ('demo'): demo id '" + excerpt(std::string(field)) + "' is out of range");
      default:
        err_.at(line_no, "field 1 ('demo'): demo id '" + excerpt(std::string(field)) + "' is not an integer");
    }
  }

  // Ends the demo being read (if any) and starts demo `id` at `line_no`, which must not have appeared yet.
  void start_demo(int line_no, int id) {
    if (in_demo_) finish_demo();
    const auto it = finished_.find(id);
    if (it != finished_.end())
      err_.at(line_no, "demo " + std::to_string(id) + " reappears after demo " + std::to_string(cur_.id) +
                           "; the rows of a demo must be contiguous (its first block is lines " +
                           std::to_string(it->second.first) + "-" + std::to_string(it->second.second) + ")");
    cur_ = DemoBuffer();
    cur_.id = id;
    cur_.first_line = line_no;
    cur_.extra.resize(set_.extra_image_names.size());
    in_demo_ = true;
  }

  void finish_demo() {
    const int T = static_cast<int>(cur_.t.size());
    if (T < 2)
      err_.at(cur_.last_line,
              "demo " + std::to_string(cur_.id) + " has " + samples_word(T) + "; at least 2 are needed");
    Demonstration demo;
    demo.id = cur_.id;
    demo.t = Eigen::Map<const Vec>(cur_.t.data(), T);
    demo.x = Eigen::Map<const Mat>(cur_.x.data(), set_.state_dim(), T);
    demo.images = std::move(cur_.images);
    demo.extra_images = std::move(cur_.extra);
    set_.demos.push_back(std::move(demo));
    finished_[cur_.id] = {cur_.first_line, cur_.last_line};
  }

  [[noreturn]] void field_error(int line_no, size_t c, const std::string& name,
                                const std::string& problem) const {
    err_.at(line_no, "field " + std::to_string(c + 1) + " ('" + excerpt(name) + "'): " + problem);
  }

  double number(int line_no, const std::vector<std::string_view>& fields, size_t c,
                const std::string& name) const {
    const std::string_view field = fields[c];
    if (field.empty()) field_error(line_no, c, name, "empty field");
    double v = 0.0;
    const ParseResult r = parse_double(field, v);
    if (r == ParseResult::kOutOfRange)
      field_error(line_no, c, name, "'" + excerpt(std::string(field)) + "' is out of range");
    if (r != ParseResult::kOk)
      field_error(line_no, c, name, "'" + excerpt(std::string(field)) + "' is not a number");
    if (!std::isfinite(v))
      field_error(line_no, c, name, "'" + excerpt(std::string(field)) + "' is not finite (NaN/Inf)");
    return v;
  }

  void read_image_field(int line_no, const std::vector<std::string_view>& fields, size_t c,
                        const Column& col) {
    const std::string& name =
        col.kind == Column::kImage ? std::string(kImagePrefix) : set_.extra_image_names[col.index];
    if (fields[c].empty()) field_error(line_no, c, name, "empty field");
    if (has_quote_or_cr(fields[c]))
      field_error(line_no, c, name, "'" + excerpt(std::string(fields[c])) + "' " + kNoQuoting);
    if (col.kind == Column::kImage)
      cur_.images.emplace_back(fields[c]);
    else
      cur_.extra[col.index].emplace_back(fields[c]);
  }

  const CsvError err_;
  DemoSet set_;
  std::vector<Column> columns_;  // for fields 2.. of a row
  bool have_header_ = false;
  std::map<int, std::pair<int, int>> finished_;  // id -> (first line, last line) of its block
  DemoBuffer cur_;
  bool in_demo_ = false;
};

void check_name_is_writable(const DemoSet& set, const std::string& name, const char* what) {
  if (name.empty()) throw std::runtime_error(set_name(set) + ": empty " + what + " name");
  if (name.find_first_of(",\"\r\n") != std::string::npos || trim(name) != name)
    throw std::runtime_error(set_name(set) + ": " + what + " name '" + name +
                             "' contains a comma, quote, newline or surrounding blanks");
}

}  // namespace

DemoSet load_demo_csv(const std::string& path) {
  return parse_demo_csv(read_input_file(path),
                        path);  // a regular file of bounded size, or an error naming it
}

DemoSet parse_demo_csv(std::string text, const std::string& source) {
  const CsvError err(source);
  if (starts_with(text, "\xEF\xBB\xBF")) text.erase(0, 3);  // UTF-8 byte order mark
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) err.file("empty file");
  DemoCsvReader reader(source);
  size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string_view line(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::string_view body = trim(line);
    if (body.empty() || body.front() == '#') continue;
    reader.read_line(line_no, body);
  }
  return reader.finish(line_no);
}
void validate_demo_set(const DemoSet& set) {
  const std::string name = set_name(set);
  const int d = set.state_dim();
  if (d == 0) throw std::runtime_error(name + ": no state names");
  std::set<std::string> names = {"demo", "t"};
  for (const auto& n : set.state_names) {
    check_name_is_writable(set, n, "state column");
    if (starts_with(n, kImagePrefix))
      throw std::runtime_error(name + ": state column name '" + n + "' starts with 'image' (reserved)");
    if (!names.insert(n).second) throw std::runtime_error(name + ": column name '" + n + "' appears twice");
  }
  for (const auto& n : set.extra_image_names) {
    check_name_is_writable(set, n, "image column");
    if (!starts_with(n, kImagePrefix) || n == kImagePrefix)
      throw std::runtime_error(name + ": extra image column name '" + n +
                               "' must start with 'image' and differ from it");
    if (!names.insert(n).second) throw std::runtime_error(name + ": column name '" + n + "' appears twice");
  }
  if (set.demos.empty()) throw std::runtime_error(name + ": no demonstrations");
  std::set<int> ids;
  for (const auto& demo : set.demos) {
    const std::string where = name + ": demo " + std::to_string(demo.id) + ": ";
    if (!ids.insert(demo.id).second) throw std::runtime_error(where + "id used by more than one demo");
    const int T = demo.samples();
    if (T < 2) throw std::runtime_error(where + "has " + samples_word(T) + "; at least 2 are needed");
    if (demo.x.rows() != d || demo.x.cols() != T)
      throw std::runtime_error(where + "x is " + std::to_string(demo.x.rows()) + " x " +
                               std::to_string(demo.x.cols()) + ", expected " + std::to_string(d) + " x " +
                               std::to_string(T));
    if (!demo.t.allFinite() || !demo.x.allFinite()) throw std::runtime_error(where + "non-finite value");
    for (int j = 1; j < T; ++j)
      if (!(demo.t[j] > demo.t[j - 1]))
        throw std::runtime_error(where + "time is not strictly increasing at sample " + std::to_string(j));
    const size_t want_images = set.has_image_column ? static_cast<size_t>(T) : 0;
    if (demo.images.size() != want_images)
      throw std::runtime_error(where + "has " + std::to_string(demo.images.size()) +
                               " image entries, expected " + std::to_string(want_images));
    if (demo.extra_images.size() != set.extra_image_names.size())
      throw std::runtime_error(where + "has " + std::to_string(demo.extra_images.size()) +
                               " extra image columns, expected " +
                               std::to_string(set.extra_image_names.size()));
    for (const auto& column : demo.extra_images)
      if (column.size() != static_cast<size_t>(T))
        throw std::runtime_error(where + "an extra image column has " + std::to_string(column.size()) +
                                 " entries, expected " + std::to_string(T));
  }
}

void save_demo_csv(const std::string& path, const DemoSet& set) {
  validate_demo_set(set);
  auto check_string = [&](const std::string& s, int id, int j) {
    if (s.empty() || s.find_first_of(",\"\r\n") != std::string::npos || trim(s) != s)
      throw std::runtime_error(path + ": demo " + std::to_string(id) + " sample " + std::to_string(j) +
                               ": image field '" + s +
                               "' is empty or holds a comma, quote, newline or surrounding blanks");
  };
  std::string out = "# andp demonstrations: demo id, time [s], states";
  out += set.has_image_column || !set.extra_image_names.empty() ? ", image columns\n" : "\n";
  out += "demo,t";
  for (const auto& n : set.state_names) out += "," + n;
  if (set.has_image_column) out += ",image";
  for (const auto& n : set.extra_image_names) out += "," + n;
  out += '\n';
  for (const auto& demo : set.demos) {
    const std::string id = std::to_string(demo.id);
    for (int j = 0; j < demo.samples(); ++j) {
      out += id;
      out += ',';
      out += format_double(demo.t[j]);
      for (int r = 0; r < demo.x.rows(); ++r) {
        out += ',';
        out += format_double(demo.x(r, j));
      }
      if (set.has_image_column) {
        check_string(demo.images[j], demo.id, j);
        out += ',';
        out += demo.images[j];
      }
      for (const auto& column : demo.extra_images) {
        check_string(column[j], demo.id, j);
        out += ',';
        out += column[j];
      }
      out += '\n';
    }
  }
  write_file_atomic(path, out);
}

}  // namespace andp
