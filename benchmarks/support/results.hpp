#pragma once
// Result tables and reports: Markdown for people, CSV for scripts, JSON for provenance. All files are
// written atomically, so an interrupted run never replaces a good table with half of one.
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

namespace andp::bench {

// The 25th, 50th and 75th percentiles of a set of values, kept with the values (scaled to the column's unit)
// so the JSON can feed a box plot. Markdown shows "p25 / median / p75" to 3 significant digits; the CSV
// splits the column into "<column> p25", "<column> median" and "<column> p75".
struct Percentiles {
  double p25, median, p75;
  int count;
  std::vector<double> values;
};
// k of n (runs converged, pushes recovered). Markdown shows "k/n"; the CSV splits the column into
// "<column>" (k) and "<column> of" (n).
struct CountOf {
  long long count, of;
};

// A record's value of a metric that does not apply to the method (the velocity errors of a DMP, which has
// no velocity at a state); tables print "-" for it.
inline constexpr const char* kNotApplicable = "n/a";

// A string in a Percentiles or CountOf column ("-": not applicable) is an empty field in the CSV, so every
// CSV field below a number-valued header is a number or empty.
using Cell = std::variant<std::string, double, long long, Percentiles, CountOf>;

class Table {
 public:
  Table(std::string title, std::vector<std::string> columns);
  void add_row(std::vector<Cell> row);  // must have one cell per column
  const std::string& title() const { return title_; }
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<Cell>>& rows() const { return rows_; }
  std::string to_markdown(int significant_digits = 4) const;
  std::string to_csv() const;  // full precision, one number per field (Percentiles and CountOf split)
  // Rows of cells: numbers as numbers (non-finite ones as "inf"/"nan"), Percentiles as {"p25", "median",
  // "p75", "n", "values"}, CountOf as {"count", "of"}, strings as strings.
  nlohmann::json to_json() const;

 private:
  std::string title_;
  std::vector<std::string> columns_;
  std::vector<std::vector<Cell>> rows_;
};

// Formats a double with `digits` significant digits; inf/NaN as "inf"/"nan".
std::string format_number(double v, int digits = 4);

// One experiment's output: <dir>/<name>.md (tables, notes, figures, provenance), <name>.csv per table
// (<name>.csv for the first, <name>_<k>.csv after), and <name>.json (config, provenance, all tables).
class Report {
 public:
  Report(std::string dir, std::string name, std::string title, nlohmann::json config);
  void add_table(const Table& table);
  void add_note(const std::string& markdown);
  void add_figure(const std::string& file_name, const std::string& caption);  // file in dir
  const std::string& dir() const { return dir_; }
  std::string path(const std::string& file_name) const;  // dir/file_name
  // A named scalar that CI compares with the thresholds in benchmarks/regression_thresholds.json
  // (e.g. "andp.far_converged_fraction_min"). Written to <name>.json under "metrics".
  void add_metric(const std::string& name, double value) { metrics_[name] = value; }
  void set_wall_seconds(double s) { wall_seconds_ = s; }
  void set_seed(unsigned long long seed) { seed_ = seed; }
  // The driver program (its file name) and the command-line options that define the experiment (run_driver
  // leaves out where it reads and writes and how it is split), so that scripts/reproduce.sh can run it again.
  // Written under "driver" and "options".
  void set_command(std::string driver, std::vector<std::string> options) {
    driver_ = std::move(driver);
    options_ = std::move(options);
  }
  void write() const;

 private:
  std::string dir_, name_, title_;
  nlohmann::json config_;
  std::vector<Table> tables_;
  std::vector<std::string> blocks_;  // notes and figures in order, as Markdown
  nlohmann::json metrics_ = nlohmann::json::object();
  double wall_seconds_ = 0;
  unsigned long long seed_ = 0;
  std::string driver_;
  std::vector<std::string> options_;
};

// The percentiles of values * scale (e.g. 1000: metres to millimetres); an empty set gives NaNs and count 0.
Percentiles percentiles_of(const std::vector<double>& values, double scale = 1);

}  // namespace andp::bench
