#include "support/results.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "andp/eval/statistics.hpp"
#include "common/run_info.hpp"

namespace andp::bench {
namespace {

std::string cell_text(const Cell& c, int digits) {
  if (const auto* s = std::get_if<std::string>(&c)) return *s;
  if (const auto* i = std::get_if<long long>(&c)) return std::to_string(*i);
  return format_number(std::get<double>(c), digits);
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
  std::ostringstream os;
  for (size_t k = 0; k < columns_.size(); ++k) os << (k ? "," : "") << csv_escape(columns_[k]);
  os << "\n";
  for (const auto& row : rows_) {
    for (size_t k = 0; k < row.size(); ++k) os << (k ? "," : "") << csv_escape(cell_text(row[k], 17));
    os << "\n";
  }
  return os.str();
}

nlohmann::json Table::to_json() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : rows_) {
    nlohmann::json r = nlohmann::json::array();
    for (const auto& c : row) {
      if (const auto* s = std::get_if<std::string>(&c))
        r.push_back(*s);
      else if (const auto* i = std::get_if<long long>(&c))
        r.push_back(*i);
      else {
        const double v = std::get<double>(c);
        r.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(format_number(v)));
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
     << "- seed: " << seed_ << "\n"
     << "- config:\n\n```json\n"
     << config_.dump(2) << "\n```\n";
  nlohmann::json j = {{"title", title_},
                      {"config", config_},
                      {"seed", seed_},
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

Percentiles percentiles_of(const std::vector<double>& values) {
  if (values.empty()) return {std::nan(""), std::nan(""), std::nan(""), 0};
  return {percentile(values, 25), percentile(values, 50), percentile(values, 75),
          static_cast<int>(values.size())};
}

}  // namespace andp::bench
