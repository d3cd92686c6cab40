// CSV I/O of docs/formats.md: parse_csv, write_csv, format_number.
// Every user error must throw CsvError whose message names FILE:LINE:COLUMN and the column.
#include <smactl/trajectories/csv.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>

namespace {

using smactl::trajectories::CsvError;
using smactl::trajectories::CsvTable;
using smactl::trajectories::format_number;
using smactl::trajectories::parse_csv;
using smactl::trajectories::write_csv;

/// The message of the CsvError that parsing `text` throws; fails the test if nothing is thrown.
std::string parse_error(const std::string& text, const std::string& source = "H.csv") {
  try {
    parse_csv(text, source);
  } catch (const CsvError& e) {
    return e.what();
  }
  ADD_FAILURE() << "parse_csv accepted:\n" << text;
  return "";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "message: " << (haystack)

TEST(CsvParse, HeaderRowsAndLineNumbers) {
  const CsvTable t = parse_csv("time_s,force_N\n0,1.5\n0.1,-2e3\n", "a.csv");
  EXPECT_EQ(t.source, "a.csv");
  ASSERT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.columns[0], "time_s");
  EXPECT_EQ(t.columns[1], "force_N");
  EXPECT_EQ(t.header_line, 1);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][0], 0.0);
  EXPECT_EQ(t.rows[0][1], 1.5);
  EXPECT_EQ(t.rows[1][0], 0.1);
  EXPECT_EQ(t.rows[1][1], -2000.0);
  EXPECT_EQ(t.line_numbers, (std::vector<int>{2, 3}));
  EXPECT_EQ(t.find("force_N"), std::optional<std::size_t>(1));
  EXPECT_EQ(t.find("force"), std::nullopt);
  EXPECT_EQ(t.require("time_s"), 0u);
}

TEST(CsvParse, NoTrailingNewlineAndHeaderOnly) {
  const CsvTable t = parse_csv("x_mm\n3", "b.csv");
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0][0], 3.0);
  const CsvTable h = parse_csv("x_mm,y_mm\n", "c.csv");
  EXPECT_EQ(h.columns.size(), 2u);
  EXPECT_TRUE(h.rows.empty());
}

TEST(CsvParse, MetadataLines) {
  const std::string text =
      "# material: niti-default\n"
      "#source:  rig 3 , run 7  \n"
      "# a comment without a colon\n"
      "strain,temperature_C\n"
      "0,75\n"
      "# note: among the rows\n"
      "0.01,75\n";
  const CsvTable t = parse_csv(text, "m.csv");
  EXPECT_EQ(t.metadata.size(), 3u);
  EXPECT_EQ(t.metadata.at("material"), "niti-default");
  EXPECT_EQ(t.metadata.at("source"), "rig 3 , run 7");  // value trimmed, inner text kept
  EXPECT_EQ(t.metadata.at("note"), "among the rows");
  EXPECT_EQ(t.header_line, 4);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.line_numbers, (std::vector<int>{5, 7}));
}

TEST(CsvParse, CrlfLineEndings) {
  const CsvTable t = parse_csv("# k: v\r\nstrain,stress_MPa\r\n0.01,100\r\n0.02,200\r\n", "w.csv");
  EXPECT_EQ(t.metadata.at("k"), "v");
  ASSERT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.columns[1], "stress_MPa");  // no '\r' left on the last name
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1][1], 200.0);
  EXPECT_EQ(t.line_numbers, (std::vector<int>{3, 4}));
}

TEST(CsvParse, BlankLinesSkippedLineNumbersKept) {
  const CsvTable t = parse_csv("\n   \nq_mm\n\n1\n \t \r\n2\n\n", "blank.csv");
  EXPECT_EQ(t.header_line, 3);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.line_numbers, (std::vector<int>{5, 7}));
}

TEST(CsvParse, SurroundingSpacesTrimmed) {
  const CsvTable t = parse_csv("  time_s ,\tcurrent_A  \n  0.5 , +1.25\t\n", "s.csv");
  ASSERT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(t.columns[0], "time_s");
  EXPECT_EQ(t.columns[1], "current_A");
  EXPECT_EQ(t.rows[0][0], 0.5);
  EXPECT_EQ(t.rows[0][1], 1.25);
}

TEST(CsvParse, Utf8ByteOrderMarkIgnored) {
  // Spreadsheets' "CSV UTF-8" export starts with a byte order mark.
  const CsvTable t = parse_csv("\xEF\xBB\xBFstrain,temperature_C\n0,75\n", "bom.csv");
  EXPECT_EQ(t.columns[0], "strain");
  EXPECT_EQ(t.require("strain"), 0u);
}

// ---------------------------------------------------------------------------------------------
// Errors: FILE:LINE:COLUMN and the column name

TEST(CsvErrors, NonNumericCell) {
  const std::string msg = parse_error("strain,temperature_C\n0,75\n0.01,  hot\n");
  EXPECT_CONTAINS(msg, "H.csv:3:8");  // 1-based character column where 'hot' starts
  EXPECT_CONTAINS(msg, "temperature_C");
  EXPECT_CONTAINS(msg, "'hot'");
}

TEST(CsvErrors, PartlyNumericCell) {
  for (const char* bad : {"1.5x", "1e", "--1", "+-1", "+", "0x10", "1 2"}) {
    const std::string msg = parse_error(std::string("a,b\n0,") + bad + "\n");
    EXPECT_CONTAINS(msg, "H.csv:2:3");
    EXPECT_CONTAINS(msg, "'b'");
  }
}

TEST(CsvErrors, EmptyCell) {
  std::string msg = parse_error("strain,stress_MPa,temperature_C\n0.01,,75\n");
  EXPECT_CONTAINS(msg, "H.csv:2:6");
  EXPECT_CONTAINS(msg, "stress_MPa");
  EXPECT_CONTAINS(msg, "empty");
  msg = parse_error("strain,stress_MPa\n0.01,  \n");
  EXPECT_CONTAINS(msg, "H.csv:2:6");
  EXPECT_CONTAINS(msg, "stress_MPa");
}

TEST(CsvErrors, NanAndInfinity) {
  for (const char* bad : {"nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity"}) {
    const std::string msg = parse_error(std::string("time_s,force_N\n0,1\n0.1,") + bad + "\n");
    EXPECT_CONTAINS(msg, "H.csv:3:5");
    EXPECT_CONTAINS(msg, "force_N");
    EXPECT_CONTAINS(msg, "finite");
  }
}

TEST(CsvErrors, TooFewCells) {
  const std::string msg = parse_error("time_s,current_A,temperature_C\n0,1,22\n0.1,1\n");
  EXPECT_CONTAINS(msg, "H.csv:3:");
  EXPECT_CONTAINS(msg, "temperature_C");  // the first column without a cell
  EXPECT_CONTAINS(msg, "2 cells, expected 3");
}

TEST(CsvErrors, TooManyCells) {
  std::string msg = parse_error("time_s,current_A\n0,1\n0.1,1,7\n");
  EXPECT_CONTAINS(msg, "H.csv:3:7");  // where the extra cell starts
  EXPECT_CONTAINS(msg, "current_A");  // the last column there is
  EXPECT_CONTAINS(msg, "3 cells, expected 2");
  msg = parse_error("time_s,current_A\n0,1,\n");  // trailing comma
  EXPECT_CONTAINS(msg, "H.csv:2:");
  EXPECT_CONTAINS(msg, "3 cells, expected 2");
}

TEST(CsvErrors, DuplicateColumn) {
  const std::string msg = parse_error("# k: v\ntime_s,force_N, time_s\n0,1,2\n");
  EXPECT_CONTAINS(msg, "H.csv:2:17");
  EXPECT_CONTAINS(msg, "duplicate column 'time_s'");
}

TEST(CsvErrors, EmptyColumnName) {
  const std::string msg = parse_error("time_s,,force_N\n");
  EXPECT_CONTAINS(msg, "H.csv:1:8");
  EXPECT_CONTAINS(msg, "empty column name");
}

TEST(CsvErrors, EmptyFileHasNoHeader) {
  for (const char* text : {"", "\n\n", "# only: metadata\n\r\n"}) {
    const std::string msg = parse_error(text, "empty.csv");
    EXPECT_CONTAINS(msg, "empty.csv");
    EXPECT_CONTAINS(msg, "no header");
  }
}

TEST(CsvErrors, RequireMissingColumnNamesWhatExists) {
  const CsvTable t = parse_csv("\n# k: v\ntime_s,force_N\n0,1\n", "r.csv");
  try {
    t.require("temperature_C");
    FAIL() << "require() of a missing column did not throw";
  } catch (const CsvError& e) {
    const std::string msg = e.what();
    EXPECT_CONTAINS(msg, "r.csv:3");  // the header line
    EXPECT_CONTAINS(msg, "temperature_C");
    EXPECT_CONTAINS(msg, "time_s, force_N");
  }
}

TEST(CsvErrors, ReadMissingFileNamesPath) {
  try {
    smactl::trajectories::read_csv_file("/nonexistent/dir/x.csv");
    FAIL() << "no error for a missing file";
  } catch (const CsvError& e) {
    EXPECT_CONTAINS(std::string(e.what()), "/nonexistent/dir/x.csv");
  }
}

// ---------------------------------------------------------------------------------------------
// Writing and number formatting

TEST(CsvWrite, MetadataHeaderRowsAndReadBack) {
  std::ostringstream os;
  write_csv(os, {"strain", "stress_MPa"}, {{"0", "1.5"}, {"0.01", "-2"}},
            {{"material", "niti-default"}, {"source", "H.csv"}});
  EXPECT_EQ(os.str(),
            "# material: niti-default\n# source: H.csv\nstrain,stress_MPa\n0,1.5\n0.01,-2\n");
  const CsvTable t = parse_csv(os.str(), "out.csv");
  EXPECT_EQ(t.metadata.at("material"), "niti-default");
  EXPECT_EQ(t.metadata.at("source"), "H.csv");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"strain", "stress_MPa"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1][1], -2.0);
}

double bits_to_double(std::uint64_t bits) {
  double d;
  std::memcpy(&d, &bits, sizeof d);
  return d;
}

void expect_round_trip(double v) {
  const std::string s = format_number(v);
  const CsvTable t = parse_csv("v\n" + s + "\n", "rt.csv");
  ASSERT_EQ(t.rows.size(), 1u) << s;
  const double back = t.rows[0][0];
  // Exact: same bits (also keeps the sign of zero).
  EXPECT_EQ(std::memcmp(&back, &v, sizeof v), 0) << "value " << v << " written as '" << s << "'";
}

TEST(CsvFormat, RoundTripsExactly) {
  const double values[] = {0.0,
                           -0.0,
                           1.0,
                           -1.0,
                           0.1,
                           1.0 / 3.0,
                           2.0 / 3.0,
                           0.06,
                           75.0,
                           1e6,
                           137.959601821,
                           -319.181572932e6,
                           1e-300,
                           1e300,
                           123456789012345678.0,
                           std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::lowest(),
                           std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::epsilon(),
                           std::numeric_limits<double>::denorm_min(),
                           std::nextafter(1.0, 2.0),
                           std::nextafter(0.1, 0.0)};
  for (double v : values) {
    expect_round_trip(v);
  }
  std::mt19937_64 rng(20240531);
  std::uniform_int_distribution<std::uint64_t> bits;
  int tested = 0;
  while (tested < 20000) {
    const double v = bits_to_double(bits(rng));
    if (!std::isfinite(v)) continue;
    expect_round_trip(v);
    ++tested;
  }
}

TEST(CsvFormat, ShortestText) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(75.0), "75");
  EXPECT_EQ(format_number(-2.5), "-2.5");
  EXPECT_EQ(format_number(1e-7), "1e-07");
  // 17 significant digits only where needed.
  EXPECT_EQ(format_number(0.1 + 0.2), "0.30000000000000004");
}

}  // namespace
