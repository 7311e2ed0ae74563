#include "support/results.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "andp/eval/statistics.hpp"
#include "common/run_info.hpp"

namespace andp::bench {
namespace {

// Percentile cells keep 3 significant digits in Markdown whatever the table's digits: three numbers side by
// side are read as a spread, not as values to copy.
constexpr int kPercentileDigits = 3;

std::string cell_text(const Cell& c, int digits) {
  if (const auto* s = std::get_if<std::string>(&c)) return *s;
  if (const auto* i = std::get_if<long long>(&c)) return std::to_string(*i);
  if (const auto* p = std::get_if<Percentiles>(&c)) {
    if (p->count == 0) return "-";
    const int d = std::min(digits, kPercentileDigits);
    return format_number(p->p25, d) + " / " + format_number(p->median, d) + " / " + format_number(p->p75, d);
  }
  if (const auto* k = std::get_if<CountOf>(&c)) return std::to_string(k->count) + "/" + std::to_string(k->of);
  return format_number(std::get<double>(c), digits);
}

nlohmann::json number_json(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(format_number(v));
}

// How many CSV fields a column takes: 3 if any row holds Percentiles there, 2 for CountOf, else 1.
enum class ColumnShape { kPlain, kPercentiles, kCountOf };

ColumnShape column_shape(const std::vector<std::vector<Cell>>& rows, size_t k) {
  for (const auto& row : rows) {
    if (std::holds_alternative<Percentiles>(row[k])) return ColumnShape::kPercentiles;
    if (std::holds_alternative<CountOf>(row[k])) return ColumnShape::kCountOf;
  }
  return ColumnShape::kPlain;
}

std::string csv_escape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += (ch == '"') ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

}  // namespace

std::string format_number(double v, int digits) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

Table::Table(std::string title, std::vector<std::string> columns)
    : title_(std::move(title)), columns_(std::move(columns)) {}

void Table::add_row(std::vector<Cell> row) {
  if (row.size() != columns_.size())
    throw std::invalid_argument("table '" + title_ + "': row has " + std::to_string(row.size()) +
                                " cells, expected " + std::to_string(columns_.size()));
  rows_.push_back(std::move(row));
}

std::string Table::to_markdown(int digits) const {
  std::ostringstream os;
  os << "|";
  for (const auto& c : columns_) os << " " << c << " |";
  os << "\n|";
  for (size_t k = 0; k < columns_.size(); ++k) os << (k == 0 ? " --- |" : " ---: |");
  os << "\n";
  for (const auto& row : rows_) {
    os << "|";
    for (const auto& c : row) os << " " << cell_text(c, digits) << " |";
    os << "\n";
  }
  return os.str();
}

std::string Table::to_csv() const {
  std::vector<ColumnShape> shapes(columns_.size());
  for (size_t k = 0; k < columns_.size(); ++k) shapes[k] = column_shape(rows_, k);
  std::vector<std::string> header;
  for (size_t k = 0; k < columns_.size(); ++k) {
    if (shapes[k] == ColumnShape::kPercentiles) {
      for (const char* part : {" p25", " median", " p75"}) header.push_back(columns_[k] + part);
    } else if (shapes[k] == ColumnShape::kCountOf) {
      header.push_back(columns_[k]);
      header.push_back(columns_[k] + " of");
    } else {
      header.push_back(columns_[k]);
    }
  }
  std::ostringstream os;
  for (size_t k = 0; k < header.size(); ++k) os << (k ? "," : "") << csv_escape(header[k]);
  os << "\n";
  for (const auto& row : rows_) {
    std::vector<std::string> fields;
    for (size_t k = 0; k < row.size(); ++k) {
      const Cell& c = row[k];
      if (shapes[k] == ColumnShape::kPercentiles) {
        const auto* p = std::get_if<Percentiles>(&c);
        for (double v : {p ? p->p25 : 0, p ? p->median : 0, p ? p->p75 : 0})
          fields.push_back(p && p->count > 0 ? format_number(v, 17) : "");
      } else if (shapes[k] == ColumnShape::kCountOf) {
        const auto* n = std::get_if<CountOf>(&c);
        fields.push_back(n ? std::to_string(n->count) : "");
        fields.push_back(n ? std::to_string(n->of) : "");
      } else {
        fields.push_back(cell_text(c, 17));
      }
    }
    for (size_t k = 0; k < fields.size(); ++k) os << (k ? "," : "") << csv_escape(fields[k]);
    os << "\n";
  }
  return os.str();
}

nlohmann::json Table::to_json() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : rows_) {
    nlohmann::json r = nlohmann::json::array();
    for (const auto& c : row) {
      if (const auto* s = std::get_if<std::string>(&c)) {
        r.push_back(*s);
      } else if (const auto* i = std::get_if<long long>(&c)) {
        r.push_back(*i);
      } else if (const auto* p = std::get_if<Percentiles>(&c)) {
        nlohmann::json values = nlohmann::json::array();
        for (double v : p->values) values.push_back(number_json(v));
        r.push_back({{"p25", number_json(p->p25)},
                     {"median", number_json(p->median)},
                     {"p75", number_json(p->p75)},
                     {"n", p->count},
                     {"values", values}});
      } else if (const auto* k = std::get_if<CountOf>(&c)) {
        r.push_back({{"count", k->count}, {"of", k->of}});
      } else {
        r.push_back(number_json(std::get<double>(c)));
      }
    }
    rows.push_back(r);
  }
  return {{"title", title_}, {"columns", columns_}, {"rows", rows}};
}

Report::Report(std::string dir, std::string name, std::string title, nlohmann::json config)
    : dir_(std::move(dir)), name_(std::move(name)), title_(std::move(title)), config_(std::move(config)) {}

void Report::add_table(const Table& table) {
  tables_.push_back(table);
  blocks_.push_back("### " + table.title() + "\n\n" + table.to_markdown() + "\n");
}

void Report::add_note(const std::string& markdown) { blocks_.push_back(markdown + "\n"); }

void Report::add_figure(const std::string& file_name, const std::string& caption) {
  blocks_.push_back("![" + caption + "](" + file_name + ")\n\n*" + caption + "*\n");
}

std::string Report::path(const std::string& file_name) const { return dir_ + "/" + file_name; }

void Report::write() const {
  const RunInfo info = collect_run_info();
  std::ostringstream md;
  md << "# " << title_ << "\n\n";
  for (const auto& b : blocks_) md << b << "\n";
  if (!metrics_.empty()) {
    md << "## Regression metrics\n\n| metric | value |\n| --- | ---: |\n";
    for (auto it = metrics_.begin(); it != metrics_.end(); ++it)
      md << "| " << it.key() << " | " << format_number(it.value().get<double>(), 6) << " |\n";
    md << "\n";
  }
  md << "## Provenance\n\n"
     << "- git revision: `" << info.git_revision << "`\n"
     << "- machine: " << info.machine << "\n"
     << "- written: " << info.started_utc << "\n"
     << "- wall time: " << format_number(wall_seconds_, 4) << " s\n"
     << "- build: " << info.build << "\n"
     << "- seed: " << seed_ << "\n"
     << "- command: `" << driver_ << "`";
  for (const auto& o : options_) md << " `" << o << "`";
  md << "\n";
  md << "- config:\n\n```json\n" << config_.dump(2) << "\n```\n";
  nlohmann::json j = {{"title", title_},
                      {"config", config_},
                      {"seed", seed_},
                      {"driver", driver_},
                      {"options", options_},
                      {"wall_seconds", wall_seconds_},
                      {"provenance", to_json(info)},
                      {"metrics", metrics_},
                      {"tables", nlohmann::json::array()}};
  for (size_t k = 0; k < tables_.size(); ++k) {
    j["tables"].push_back(tables_[k].to_json());
    const std::string csv = k == 0 ? name_ + ".csv" : name_ + "_" + std::to_string(k) + ".csv";
    write_file_atomic(path(csv), tables_[k].to_csv());
  }
  write_file_atomic(path(name_ + ".json"), j.dump(2) + "\n");
  write_file_atomic(path(name_ + ".md"), md.str());
}

Percentiles percentiles_of(const std::vector<double>& values, double scale) {
  if (values.empty()) return {std::nan(""), std::nan(""), std::nan(""), 0, {}};
  std::vector<double> scaled(values.size());
  for (size_t k = 0; k < values.size(); ++k) scaled[k] = scale * values[k];
  return {percentile(scaled, 25), percentile(scaled, 50), percentile(scaled, 75),
          static_cast<int>(scaled.size()), scaled};
}

}  // namespace andp::bench
