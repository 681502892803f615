// RFC 4180 records in the dataset readers: quoted fields holding line breaks, delimiters and doubled
// quotes; line numbers after a multi-line record; an unterminated quote reported where it starts.
#include <gtest/gtest.h>

#include <string>

#include "core/replay/dataset.h"
#include "core/replay/delimited_text.h"

namespace qprio::replay {
namespace {

TEST(Rfc4180, QuotedFieldMayHoldALineBreak) {
  const auto d = parse_dataset("cycle,test,verdict,duration\n"
                               "1,\"Suite.test\nsecond line\",failed,0.5\n"
                               "1,plain,passed,1\n",
                               Format::csv);
  ASSERT_EQ(d.cycles.size(), 1u);
  ASSERT_EQ(d.cycles[0].results.size(), 2u);
  EXPECT_EQ(d.cycles[0].results[0].test, "Suite.test\nsecond line");
  EXPECT_EQ(d.cycles[0].results[0].verdict, tcp::Verdict::failed);
  EXPECT_EQ(d.cycles[0].results[1].test, "plain");
  EXPECT_EQ(d.rows, 2u);
}

TEST(Rfc4180, QuotedFieldMayHoldCrlfDelimitersAndDoubledQuotes) {
  const auto d = parse_dataset("cycle,test,verdict,duration\r\n"
                               "1,\"a,\"\"b\"\"\r\nc\",passed,2\r\n",
                               Format::csv);
  ASSERT_EQ(d.cycles.size(), 1u);
  ASSERT_EQ(d.cycles[0].results.size(), 1u);
  EXPECT_EQ(d.cycles[0].results[0].test, "a,\"b\"\r\nc");
  EXPECT_DOUBLE_EQ(d.cycles[0].results[0].duration, 2.0);
}

TEST(Rfc4180, LineNumbersCountTheBreaksInsideQuotes) {
  // The bad row starts on line 5: the quoted name above it spans lines 2-4.
  try {
    parse_dataset("cycle,test,verdict,duration\n"
                  "1,\"x\n\ny\",passed,1\n"
                  "2,z,maybe,1\n",
                  Format::csv);
    FAIL() << "expected a DatasetError";
  } catch (const DatasetError& e) {
    EXPECT_EQ(e.line(), 5u) << e.what();
  }
}

TEST(Rfc4180, UnterminatedQuoteIsAnErrorAtTheLineItStarts) {
  try {
    parse_dataset("cycle,test,verdict,duration\n"
                  "1,ok,passed,1\n"
                  "2,\"never closed,passed,1\n"
                  "3,other,passed,1\n",
                  Format::csv);
    FAIL() << "expected a DatasetError";
  } catch (const DatasetError& e) {
    EXPECT_EQ(e.line(), 3u) << e.what();
    EXPECT_NE(std::string(e.what()).find("unterminated"), std::string::npos) << e.what();
  }
}

TEST(Rfc4180, AQuoteInsideAnUnquotedFieldIsContentNotAnOpeningQuote) {
  // Only a quote at the start of a field opens a quoted field; this one must not swallow the next line.
  const auto d = parse_dataset("cycle,test,verdict,duration\n"
                               "1,say\"hi,passed,1\n"
                               "1,next,failed,1\n",
                               Format::csv);
  ASSERT_EQ(d.cycles.size(), 1u);
  ASSERT_EQ(d.cycles[0].results.size(), 2u);
  EXPECT_EQ(d.cycles[0].results[0].test, "say\"hi");
}

TEST(Rfc4180, SemicolonRecordsOfRetecsFollowTheSameRule) {
  text::LineCursor cursor("a;\"b\nc\";d\ne;f\n");
  std::string_view record;
  ASSERT_TRUE(cursor.next_record(record, ';'));
  EXPECT_EQ(record, "a;\"b\nc\";d");
  EXPECT_EQ(cursor.line_number(), 1u);
  ASSERT_TRUE(cursor.next_record(record, ';'));
  EXPECT_EQ(record, "e;f");
  EXPECT_EQ(cursor.line_number(), 3u);
  EXPECT_FALSE(cursor.next_record(record, ';'));
}

}  // namespace
}  // namespace qprio::replay
