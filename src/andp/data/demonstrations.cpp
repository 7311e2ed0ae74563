#include "andp/data/demonstrations.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string_view>

#include "andp/core/limits.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"

namespace andp {
namespace {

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

std::string format_double(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip form
  if (ec != std::errc()) throw std::runtime_error("format_double: to_chars failed");
  return std::string(buf, ptr);
}

std::string samples_word(int n) { return std::to_string(n) + (n == 1 ? " sample" : " samples"); }

std::string set_name(const DemoSet& set) { return set.source.empty() ? "<demo set>" : set.source; }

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

void check_name_is_writable(const DemoSet& set, const std::string& name, const char* what) {
  if (name.empty()) throw std::runtime_error(set_name(set) + ": empty " + what + " name");
  if (name.find_first_of(",\"\r\n") != std::string::npos || trim(name) != name)
    throw std::runtime_error(set_name(set) + ": " + what + " name '" + name +
                             "' contains a comma, quote, newline or surrounding blanks");
}

void controlled_dim_check(const DemoSet& set, int controlled_dim, const char* fn) {
  if (controlled_dim < 1 || controlled_dim > set.state_dim())
    throw std::invalid_argument(std::string(fn) + ": controlled_dim " + std::to_string(controlled_dim) +
                                " is outside 1.." + std::to_string(set.state_dim()) +
                                " (the state dimension of " + set_name(set) + ")");
}

// Weights such that f'(s) ~= wa (f(a) - f(b)) + wc (f(c) - f(b)): derivative at s of the quadratic through
// (a, f(a)), (b, f(b)), (c, f(c)). Exact for quadratics, O(h^2) otherwise, for any spacing. Written on
// differences so that a motionless stretch gives exactly zero velocity.
void quadratic_derivative_weights(double a, double b, double c, double s, double& wa, double& wc) {
  wa = ((s - b) + (s - c)) / ((a - b) * (a - c));
  wc = ((s - a) + (s - b)) / ((c - a) * (c - b));
}

}  // namespace

int DemoSet::total_samples() const {
  int n = 0;
  for (const auto& d : demos) n += d.samples();
  return n;
}

DemoSet load_demo_csv(const std::string& path) {
  return parse_demo_csv(read_input_file(path),
                        path);  // a regular file of bounded size, or an error naming it
}

DemoSet parse_demo_csv(std::string text, const std::string& source) {
  const CsvError err(source);
  if (starts_with(text, "\xEF\xBB\xBF")) text.erase(0, 3);  // UTF-8 byte order mark
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) err.file("empty file");

  DemoSet set;
  set.source = source;
  std::vector<Column> columns;  // for fields 2.. of a row
  bool have_header = false;
  int d = 0;
  int n_extra = 0;
  std::map<int, std::pair<int, int>> finished;  // id -> (first line, last line) of its block
  DemoBuffer cur;
  bool in_demo = false;

  auto finish_demo = [&]() {
    const int T = static_cast<int>(cur.t.size());
    if (T < 2)
      err.at(cur.last_line,
             "demo " + std::to_string(cur.id) + " has " + samples_word(T) + "; at least 2 are needed");
    Demonstration demo;
    demo.id = cur.id;
    demo.t = Eigen::Map<const Vec>(cur.t.data(), T);
    demo.x = Eigen::Map<const Mat>(cur.x.data(), d, T);
    demo.images = std::move(cur.images);
    demo.extra_images = std::move(cur.extra);
    set.demos.push_back(std::move(demo));
    finished[cur.id] = {cur.first_line, cur.last_line};
  };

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
    const auto fields = split_fields(body);

    if (!have_header) {
      int probe = 0;
      if (parse_int(fields[0], probe) == ParseResult::kOk)
        err.at(line_no, "missing header: first line is data; expected a header 'demo,t,<state names...>'");
      if (fields.size() < 2 || fields[0] != "demo" || fields[1] != "t")
        err.at(line_no, "wrong header '" + excerpt(std::string(body)) +
                            "': the first two columns must be named 'demo' and 't'");
      if (fields.size() > static_cast<size_t>(kMaxStateDim) + 2 + kMaxImageColumns)
        err.at(line_no, "wrong header: " + std::to_string(fields.size()) + " columns; at most " +
                            std::to_string(kMaxStateDim) + " state columns (and " +
                            std::to_string(kMaxImageColumns) + " image columns) are supported");
      std::set<std::string_view> seen;
      for (size_t c = 2; c < fields.size(); ++c) {
        const std::string_view name = fields[c];
        if (name.empty()) err.at(line_no, "wrong header: column " + std::to_string(c + 1) + " has no name");
        if (name == "demo" || name == "t" || !seen.insert(name).second)
          err.at(line_no, "wrong header: column name '" + excerpt(std::string(name)) + "' appears twice");
        if (has_quote_or_cr(name))
          err.at(line_no, "wrong header: column name '" + excerpt(std::string(name)) + "' " + kNoQuoting);
        if (name == kImagePrefix) {
          set.has_image_column = true;
          columns.push_back({Column::kImage, 0});
        } else if (starts_with(name, kImagePrefix)) {
          set.extra_image_names.emplace_back(name);
          columns.push_back({Column::kExtraImage, n_extra++});
        } else {
          set.state_names.emplace_back(name);
          columns.push_back({Column::kState, d++});
        }
      }
      if (d == 0) err.at(line_no, "wrong header: no state columns after 'demo,t'");
      if (d > kMaxStateDim)
        err.at(line_no, "wrong header: " + std::to_string(d) + " state columns, above the limit of " +
                            std::to_string(kMaxStateDim));
      have_header = true;
      continue;
    }

    const size_t ncols = columns.size() + 2;
    if (fields.size() != ncols)
      err.at(line_no,
             "expected " + std::to_string(ncols) + " columns, found " + std::to_string(fields.size()));

    int id = 0;
    switch (parse_int(fields[0], id)) {
      case ParseResult::kOk:
        break;
      case ParseResult::kOutOfRange:
        err.at(line_no,
               "field 1 ('demo'): demo id '" + excerpt(std::string(fields[0])) + "' is out of range");
      default:
        err.at(line_no,
               "field 1 ('demo'): demo id '" + excerpt(std::string(fields[0])) + "' is not an integer");
    }
    if (!in_demo || id != cur.id) {
      if (in_demo) finish_demo();
      const auto it = finished.find(id);
      if (it != finished.end())
        err.at(line_no, "demo " + std::to_string(id) + " reappears after demo " + std::to_string(cur.id) +
                            "; the rows of a demo must be contiguous (its first block is lines " +
                            std::to_string(it->second.first) + "-" + std::to_string(it->second.second) + ")");
      cur = DemoBuffer();
      cur.id = id;
      cur.first_line = line_no;
      cur.extra.resize(n_extra);
      in_demo = true;
    }
    cur.last_line = line_no;

    auto field_error = [&](size_t c, const std::string& name, const std::string& problem) {
      err.at(line_no, "field " + std::to_string(c + 1) + " ('" + excerpt(name) + "'): " + problem);
    };
    auto number = [&](size_t c, const std::string& name) {
      const std::string_view field = fields[c];
      if (field.empty()) field_error(c, name, "empty field");
      double v = 0.0;
      const ParseResult r = parse_double(field, v);
      if (r == ParseResult::kOutOfRange)
        field_error(c, name, "'" + excerpt(std::string(field)) + "' is out of range");
      if (r != ParseResult::kOk)
        field_error(c, name, "'" + excerpt(std::string(field)) + "' is not a number");
      if (!std::isfinite(v))
        field_error(c, name, "'" + excerpt(std::string(field)) + "' is not finite (NaN/Inf)");
      return v;
    };

    const double t = number(1, "t");
    if (!cur.t.empty() && !(t > cur.t.back()))
      err.at(line_no, "time " + excerpt(std::string(fields[1])) + " is not greater than the previous time " +
                          format_double(cur.t.back()) + " of demo " + std::to_string(id) +
                          " (time must increase strictly within a demo)");
    cur.t.push_back(t);
    const size_t base = cur.x.size();
    cur.x.resize(base + d);
    for (size_t c = 2; c < ncols; ++c) {
      const Column& col = columns[c - 2];
      if (col.kind == Column::kState) {
        cur.x[base + col.index] = number(c, set.state_names[col.index]);
        continue;
      }
      const std::string& name =
          col.kind == Column::kImage ? std::string(kImagePrefix) : set.extra_image_names[col.index];
      if (fields[c].empty()) field_error(c, name, "empty field");
      if (has_quote_or_cr(fields[c]))
        field_error(c, name, "'" + excerpt(std::string(fields[c])) + "' " + kNoQuoting);
      if (col.kind == Column::kImage)
        cur.images.emplace_back(fields[c]);
      else
        cur.extra[col.index].emplace_back(fields[c]);
    }
  }
  if (!have_header) err.file("missing header: the file holds only comments");
  if (!in_demo) err.at(line_no, "no data rows after the header");
  finish_demo();
  return set;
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

void estimate_velocities(DemoSet& set, int controlled_dim, const VelocityConfig& cfg) {
  controlled_dim_check(set, controlled_dim, "estimate_velocities");
  if (cfg.smoothing_window < 1 || cfg.smoothing_window % 2 == 0)
    throw std::invalid_argument("estimate_velocities: smoothing_window " +
                                std::to_string(cfg.smoothing_window) + " must be odd and >= 1");
  if (!(cfg.trim_speed_fraction >= 0.0 && cfg.trim_speed_fraction < 1.0))
    throw std::invalid_argument("estimate_velocities: trim_speed_fraction " +
                                format_double(cfg.trim_speed_fraction) + " must be in [0, 1)");
  const int dc = controlled_dim;
  for (auto& demo : set.demos) {
    const std::string where = set_name(set) + ": demo " + std::to_string(demo.id) + ": ";
    const int T = demo.samples();
    if (T < 2) throw std::runtime_error(where + "has " + samples_word(T) + "; at least 2 are needed");
    if (demo.x.rows() != set.state_dim() || demo.x.cols() != T)
      throw std::runtime_error(where + "x has the wrong size for " + samples_word(T));

    Mat p = demo.x.topRows(dc);
    if (cfg.smoothing_window > 1) {
      const Mat raw = p;
      for (int j = 0; j < T; ++j) {
        const int half = std::min({cfg.smoothing_window / 2, j, T - 1 - j});
        p.col(j) = raw.middleCols(j - half, 2 * half + 1).rowwise().mean();
      }
    }

    const Vec& t = demo.t;
    Mat v(dc, T);
    if (T == 2) {
      v.col(0) = (p.col(1) - p.col(0)) / (t[1] - t[0]);
      v.col(1) = v.col(0);
    } else {
      double wa = 0.0, wc = 0.0;
      for (int j = 0; j < T; ++j) {
        const int c = std::clamp(j, 1, T - 2);  // centre of the three samples used
        quadratic_derivative_weights(t[c - 1], t[c], t[c + 1], t[j], wa, wc);
        v.col(j) = wa * (p.col(c - 1) - p.col(c)) + wc * (p.col(c + 1) - p.col(c));
      }
    }
    if (!v.allFinite()) throw std::runtime_error(where + "non-finite velocity (time steps too small?)");

    if (cfg.trim_motionless) {
      const Vec speed = v.colwise().norm().transpose();
      const double peak = speed.maxCoeff();
      if (!(peak > 0.0))
        throw std::runtime_error(where + "never moves (peak speed 0); cannot trim motionless samples");
      const double threshold = cfg.trim_speed_fraction * peak;
      int first = 0;
      while (speed[first] < threshold) ++first;
      int last = T - 1;
      while (speed[last] < threshold) --last;
      // Keep one sample either side: where the motion starts and where it stops (the attractor end).
      const int begin = std::max(0, first - 1);
      const int end = std::min(T - 1, last + 1);
      const int n = end - begin + 1;
      if (n < 2)
        throw std::runtime_error(where + "trimming motionless samples would leave " + samples_word(n) +
                                 "; at least 2 are needed");
      if (n != T) {
        demo.t = Vec(t.segment(begin, n));
        demo.x = Mat(demo.x.middleCols(begin, n));
        v = Mat(v.middleCols(begin, n));
        if (!demo.images.empty())
          demo.images = std::vector<std::string>(demo.images.begin() + begin, demo.images.begin() + end + 1);
        for (auto& column : demo.extra_images)
          if (!column.empty())
            column = std::vector<std::string>(column.begin() + begin, column.begin() + end + 1);
      }
    }
    if (cfg.zero_final_velocity) v.col(v.cols() - 1).setZero();
    demo.xdot = std::move(v);
  }
}

TrainingData stack(const DemoSet& set, int controlled_dim, const std::vector<int>& demo_indices) {
  controlled_dim_check(set, controlled_dim, "stack");
  const int n_demos = static_cast<int>(set.demos.size());
  int M = 0;
  for (const int k : demo_indices) {
    if (k < 0 || k >= n_demos)
      throw std::invalid_argument("stack: demo index " + std::to_string(k) + " is outside 0.." +
                                  std::to_string(n_demos - 1) + " (" + set_name(set) + ")");
    const Demonstration& demo = set.demos[k];
    if (demo.xdot.rows() != controlled_dim || demo.xdot.cols() != demo.samples())
      throw std::runtime_error(
          set_name(set) + ": demo " + std::to_string(demo.id) + " has xdot " +
          std::to_string(demo.xdot.rows()) + " x " + std::to_string(demo.xdot.cols()) + ", expected " +
          std::to_string(controlled_dim) + " x " + std::to_string(demo.samples()) +
          ": velocities not estimated for this controlled_dim (call estimate_velocities)");
    if (demo.x.rows() != set.state_dim() || demo.x.cols() != demo.samples())
      throw std::runtime_error(set_name(set) + ": demo " + std::to_string(demo.id) +
                               ": x has the wrong size");
    M += demo.samples();
  }
  if (M == 0) throw std::runtime_error(set_name(set) + ": no samples to stack");
  TrainingData data;
  data.x.resize(set.state_dim(), M);
  data.xdot.resize(controlled_dim, M);
  data.demo_of_sample.reserve(M);
  int m = 0;
  for (const int k : demo_indices) {
    const Demonstration& demo = set.demos[k];
    const int T = demo.samples();
    data.x.middleCols(m, T) = demo.x;
    data.xdot.middleCols(m, T) = demo.xdot;
    data.demo_of_sample.insert(data.demo_of_sample.end(), T, k);
    m += T;
  }
  return data;
}

TrainingData stack(const DemoSet& set, int controlled_dim) {
  std::vector<int> all(set.demos.size());
  for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
  return stack(set, controlled_dim, all);
}

Vec mean_final_point(const DemoSet& set, int controlled_dim) {
  controlled_dim_check(set, controlled_dim, "mean_final_point");
  if (set.demos.empty()) throw std::runtime_error(set_name(set) + ": no demonstrations for mean_final_point");
  Vec mean = Vec::Zero(controlled_dim);
  for (const auto& demo : set.demos) {
    if (demo.x.cols() == 0 || demo.x.rows() != set.state_dim())
      throw std::runtime_error(set_name(set) + ": demo " + std::to_string(demo.id) + " has no samples");
    mean += demo.x.col(demo.x.cols() - 1).head(controlled_dim);
  }
  return mean / static_cast<double>(set.demos.size());
}

}  // namespace andp
