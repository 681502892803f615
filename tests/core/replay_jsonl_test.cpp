// The JSON Lines reader (plain and gzipped), its errors by line, recall_at and the own_file_changed baseline.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/replay/dataset.h"
#include "core/replay/replay.h"

namespace qprio::replay {
namespace {

constexpr const char* kTwoCycles =
    R"({"cycle":"c1","revision":"r1","changed_files":["src/a.py","src/a.py"],"results":[{"test":"tests/test_a.py::t","verdict":"failed","duration":1.0,"file":"tests/test_a.py"},{"test":"tests/test_b.py::t","verdict":"passed","duration":2.0}]})"
    "\n\n"
    R"({"cycle":"c2","results":[{"test":"tests/test_a.py::t","verdict":"passed"},{"test":"tests/test_b.py::t","verdict":"skipped","duration":0}]})"
    "\n";

std::string gzip(const std::string& text) {
  z_stream s{};
  EXPECT_EQ(deflateInit2(&s, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&s, text.size()), '\0');
  s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  s.avail_in = static_cast<uInt>(text.size());
  s.next_out = reinterpret_cast<Bytef*>(out.data());
  s.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&s, Z_FINISH), Z_STREAM_END);
  out.resize(s.total_out);
  deflateEnd(&s);
  return out;
}

std::filesystem::path write_temp(const std::string& name, const std::string& bytes) {
  const auto path = std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "-" + name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(JsonlReader, ReadsCyclesResultsFilesAndChanges) {
  const Dataset d = parse_dataset(kTwoCycles, Format::automatic);
  EXPECT_EQ(d.format, Format::jsonl);
  ASSERT_EQ(d.cycles.size(), 2u);
  EXPECT_EQ(d.rows, 4u);
  EXPECT_EQ(d.cycles[0].changed_files, (std::vector<std::string>{"src/a.py", "src/a.py"}));  // ChangeSet merges
  EXPECT_EQ(d.cycles[0].results[0].file, "tests/test_a.py");
  EXPECT_EQ(d.cycles[0].results[1].duration, 2.0);
  EXPECT_TRUE(d.cycles[1].changed_files.empty());
  EXPECT_EQ(d.cycles[1].results[1].verdict, tcp::Verdict::skipped);
  EXPECT_EQ(d.cycles[1].first_line, 3u);
}

TEST(JsonlReader, GzippedAndPlainFilesReadAlike) {
  const auto plain = write_temp("plain.jsonl", kTwoCycles);
  const auto packed = write_temp("packed.jsonl.gz", gzip(kTwoCycles));
  const Dataset a = read_dataset(plain, Format::automatic), b = read_dataset(packed, Format::automatic);
  ASSERT_EQ(a.cycles.size(), b.cycles.size());
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.cycles[0].changed_files, b.cycles[0].changed_files);
  std::filesystem::remove(plain);
  std::filesystem::remove(packed);
}

TEST(JsonlReader, TruncatedGzipIsAnError) {
  std::string packed = gzip(kTwoCycles);
  packed.resize(packed.size() / 2);
  const auto path = write_temp("truncated.jsonl.gz", packed);
  EXPECT_THROW(read_dataset(path, Format::automatic), DatasetError);
  std::filesystem::remove(path);
}

void expect_error(const std::string& text, std::size_t line, const std::string& part) {
  try {
    parse_dataset(text, Format::jsonl);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const DatasetError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(JsonlReader, BadLinesAreNamedByLineAndField) {
  expect_error("{\"cycle\":\"a\",\"results\":[]}\n{not json\n", 2, "not valid JSON");
  expect_error(R"({"results":[]})", 1, "'cycle'");
  expect_error(R"({"cycle":"a","results":[{"test":"t","verdict":"maybe"}]})", 1, "results[0].verdict");
  expect_error(R"({"cycle":"a","results":[{"test":"t","verdict":"passed","duration":-1}]})", 1, "results[0].duration");
  expect_error(R"({"cycle":"a","changed_files":["x",3],"results":[{"test":"t","verdict":"passed"}]})", 1,
               "changed_files[1]");
  expect_error(R"({"cycle":"a","changed_files":"x","results":[]})", 1, "'changed_files'");
  expect_error(R"([1,2])", 1, "one JSON object");
}

TEST(RecallAt, CountsFailuresWithinTheFirstKTests) {
  std::vector<tcp::RankedOutcome> outcomes(1000);
  outcomes[5].failed = true;
  outcomes[200].failed = true;
  outcomes[900].failed = true;
  std::vector<std::size_t> order(outcomes.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto r = recall_at(outcomes, order);
  ASSERT_TRUE(r);
  EXPECT_NEAR((*r)[0], 1.0 / 3, 1e-12);  // 120
  EXPECT_NEAR((*r)[1], 2.0 / 3, 1e-12);  // 240
  EXPECT_NEAR((*r)[2], 2.0 / 3, 1e-12);  // 480
  EXPECT_NEAR((*r)[3], 1.0 / 3, 1e-12);  // 10%: the first 100
  EXPECT_NEAR((*r)[4], 2.0 / 3, 1e-12);  // 25%: the first 250
  EXPECT_EQ(recall_point_name(0), "120");
  EXPECT_EQ(recall_point_name(3), "10%");
  EXPECT_FALSE(recall_at(std::vector<tcp::RankedOutcome>(3), std::vector<std::size_t>{0, 1, 2}));
}

TEST(OwnFileChangedBaseline, PutsTheChangedTestFirst) {
  // c1 teaches nothing about b; in c2, b's own file changes and b fails: the baseline ranks it first.
  const std::string text =
      R"({"cycle":"c1","results":[{"test":"spec/a_spec.rb","verdict":"failed"},{"test":"spec/b_spec.rb","verdict":"passed"}]})"
      "\n"
      R"({"cycle":"c2","changed_files":["lib/b.rb"],"results":[{"test":"spec/a_spec.rb","verdict":"passed"},{"test":"spec/b_spec.rb","verdict":"failed"}]})"
      "\n";
  const ReplaySummary s = replay(parse_dataset(text, Format::automatic), ReplayOptions{});
  EXPECT_EQ(s.cycles_with_changes, 1u);
  // Cycle 1: either order of two tests with one failure; cycle 2: own_file_changed is optimal, latest_failure not.
  EXPECT_GT(*s.of(Ranker::own_file_changed).apfd(), *s.of(Ranker::latest_failure).apfd());
}

}  // namespace
}  // namespace qprio::replay
