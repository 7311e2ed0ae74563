// The result tables' three forms: Markdown for people, a tidy CSV (one number per field) for scripts, JSON
// with the raw values behind every percentile cell for plots.
#include "support/results.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace andp::bench {
namespace {

Table example_table() {
  Table t("runs", {"method", "final [mm]", "within 5 mm", "score"});
  t.add_row(
      {std::string("andp"), percentiles_of({0.001, 0.002, 0.003, 0.004, 0.005}, 1000), CountOf{5, 5}, 0.5});
  t.add_row({std::string("bc"), std::string("-"), std::string("-"), 7LL});
  return t;
}

TEST(ResultsTable, PercentilesOfScalesTheValuesAndKeepsThem) {
  const Percentiles p = percentiles_of({0.004, 0.001, 0.003, 0.002, 0.005}, 1000);
  EXPECT_NEAR(p.p25, 2, 1e-12);
  EXPECT_NEAR(p.median, 3, 1e-12);
  EXPECT_NEAR(p.p75, 4, 1e-12);
  EXPECT_EQ(p.count, 5);
  ASSERT_EQ(p.values.size(), 5u);
  EXPECT_NEAR(p.values[0], 4, 1e-12);  // in the given order, scaled
  const Percentiles none = percentiles_of({});
  EXPECT_EQ(none.count, 0);
  EXPECT_TRUE(std::isnan(none.median));
}

TEST(ResultsTable, MarkdownShowsPercentilesAndCounts) {
  const std::string md = example_table().to_markdown();
  EXPECT_NE(md.find("| andp | 2 / 3 / 4 | 5/5 | 0.5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| bc | - | - | 7 |"), std::string::npos) << md;
}

TEST(ResultsTable, CsvHasOneNumberPerField) {
  const std::string csv = example_table().to_csv();
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header,
            "method,final [mm] p25,final [mm] median,final [mm] p75,within 5 mm,within 5 mm of,score");
  EXPECT_NE(csv.find("\nandp,2,3,4,5,5,0.5\n"), std::string::npos) << csv;
  // Not applicable: empty fields, never "-" under a numeric header.
  EXPECT_NE(csv.find("\nbc,,,,,,7\n"), std::string::npos) << csv;
}

TEST(ResultsTable, CsvEmptyPercentilesAreEmptyFields) {
  Table t("t", {"x"});
  t.add_row({percentiles_of({})});
  EXPECT_EQ(t.to_csv(), "x p25,x median,x p75\n,,\n");
}

TEST(ResultsTable, JsonKeepsValuesForBoxPlots) {
  const nlohmann::json j = example_table().to_json();
  const auto& p = j.at("rows")[0][1];
  EXPECT_DOUBLE_EQ(p.at("median").get<double>(), 3);
  EXPECT_EQ(p.at("n").get<int>(), 5);
  EXPECT_EQ(p.at("values").size(), 5u);
  EXPECT_EQ(j.at("rows")[0][2], (nlohmann::json{{"count", 5}, {"of", 5}}));
  EXPECT_EQ(j.at("rows")[1][1], "-");
}

TEST(ResultsTable, NonFiniteNumbersAreNamedInJsonAndCsv) {
  Table t("t", {"time to converge [s]", "x"});
  const double inf = std::numeric_limits<double>::infinity();
  t.add_row({percentiles_of({1.0, inf, inf}), inf});
  const nlohmann::json j = t.to_json();
  EXPECT_EQ(j.at("rows")[0][0].at("p75"), "inf");
  EXPECT_EQ(j.at("rows")[0][0].at("values")[2], "inf");
  EXPECT_EQ(j.at("rows")[0][1], "inf");
  EXPECT_NE(t.to_csv().find("\ninf,inf,inf,inf\n"), std::string::npos) << t.to_csv();
}

TEST(ResultsTable, RowOfTheWrongWidthIsRefused) {
  Table t("named", {"a", "b"});
  EXPECT_THROW(t.add_row({1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace andp::bench
