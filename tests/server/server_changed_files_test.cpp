// changed_files on prioritize and cycle bodies and a result's file: each bad value refused with a 400
// naming the field (changed_files[3], results[5].file), limits, the list read as given and treated as a
// set by the service (sorted, duplicates merged), and the content hash telling cycles with different
// changed files apart. In process: the service's store is a real SQLite file.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/service/cycle_identity.h"
#include "server/service/model_mapping.h"
#include "server/service/project_model.h"
#include "server/service/validation.h"
#include "tests/support/server_fixture.h"

namespace qprio::server {
namespace {

using nlohmann::json;
using qprio::testing::api_error_of;

json cycle_with(json changed_files) {
  json body = json::parse(R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":1}]})");
  body["changed_files"] = std::move(changed_files);
  return body;
}

json prioritize_with(json changed_files) {
  json body = json::parse(R"({"tests":["a","b"],"cycle":"c1"})");
  body["changed_files"] = std::move(changed_files);
  return body;
}

// The body reader refuses `body` with a 400 whose message starts with `field`.
template <class Parse>
void expect_refused(Parse&& parse_body, const json& body, const std::string& field) {
  const ApiError e = api_error_of([&] { parse_body(body.dump()); });
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_request");
  EXPECT_EQ(std::string(e.what()).rfind(field, 0), 0u) << "message: " << e.what() << "\nwanted first: " << field;
}

void expect_cycle_refused(const json& body, const std::string& field) {
  expect_refused([](const std::string& text) { parse_cycle_body(text); }, body, field);
}

void expect_prioritize_refused(const json& body, const std::string& field) {
  expect_refused([](const std::string& text) { parse_prioritize_body(text); }, body, field);
}

std::string hash_of(const json& body) {
  CycleRequest request = parse_cycle_body(body.dump());
  canonical_changed_files(request.changed_files);
  return cycle_content_hash(request);
}

TEST(ChangedFilesRequest, EachBadEntryIsRefusedNamingItsIndex) {
  const std::string long_path(kMaxFilePathBytes + 1, 'x');
  for (const auto& [files, field] : std::vector<std::pair<json, std::string>>{
           {json::array({"a", "b", "c", 7}), "changed_files[3] must be a string"},
           {json::array({"a", "b", "c", ""}), "changed_files[3] must be 1 to 4096 bytes of valid UTF-8"},
           {json::array({"a", "b", "c", long_path}), "changed_files[3] must be 1 to 4096 bytes of valid UTF-8"},
           {json::array({"a", "b", "c", nullptr}), "changed_files[3] must be a string"},
           {json::array({"a", "b", "c", json::array({"d"})}), "changed_files[3] must be a string"},
           {json("src/a.c"), "changed_files must be an array"},
           {json::object({{"a", 1}}), "changed_files must be an array"},
       }) {
    SCOPED_TRACE(files.dump());
    expect_cycle_refused(cycle_with(files), field);
    expect_prioritize_refused(prioritize_with(files), field);
  }
}

TEST(ChangedFilesRequest, InvalidUtf8IsMalformedJsonNamingTheEntry) {
  const std::string body = std::string(R"({"cycle":"c1","results":[],"changed_files":["a","b","c","bad)") + "\xff" + "\"]}";
  const ApiError e = api_error_of([&] { parse_cycle_body(body); });
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_json");
  EXPECT_EQ(std::string(e.what()), "malformed JSON at byte " + std::to_string(body.find('\xff') + 1) +
                                       ": invalid UTF-8 in changed_files[3]");
}

TEST(ChangedFilesRequest, AtMostOneHundredThousandPathsAreAccepted) {
  json files = json::array();
  for (std::size_t i = 0; i < kMaxChangedFiles; ++i) files.push_back(std::string("src/f").append(std::to_string(i)).append(".c"));
  EXPECT_EQ(parse_cycle_body(cycle_with(files).dump()).changed_files.size(), kMaxChangedFiles);
  EXPECT_EQ(parse_prioritize_body(prioritize_with(files).dump()).changed_files.size(), kMaxChangedFiles);
  files.push_back("one/too/many.c");
  expect_cycle_refused(cycle_with(files), "changed_files[100000] is one too many");
  expect_prioritize_refused(prioritize_with(files), "changed_files[100000] is one too many");
}

TEST(ChangedFilesRequest, TheListIsReadAsGivenAndTheServiceHoldsItSortedWithDuplicatesMerged) {
  const json files = json::array({"src/b.c", "src/a.c", "src/b.c", "docs/x.md", "src/a.c"});
  const std::vector<std::string> given = {"src/b.c", "src/a.c", "src/b.c", "docs/x.md", "src/a.c"};
  const std::vector<std::string> want = {"docs/x.md", "src/a.c", "src/b.c"};
  EXPECT_EQ(parse_cycle_body(cycle_with(files).dump()).changed_files, given);
  EXPECT_EQ(parse_prioritize_body(prioritize_with(files).dump()).changed_files, given);
  std::vector<std::string> canonical = given;
  canonical_changed_files(canonical);
  EXPECT_EQ(canonical, want);
  EXPECT_TRUE(is_canonical_changed_files(want));
  EXPECT_FALSE(is_canonical_changed_files(given));

  qprio::testing::ServerStack stack;
  stack.service->rank("alpha", parse_prioritize_body(prioritize_with(files).dump()));
  EXPECT_EQ(stack.store->find_served_order("alpha", "c1")->changed_files, want);
  stack.service->ingest_cycle("alpha", parse_cycle_body(cycle_with(files).dump()));
  EXPECT_EQ(stack.store->cycle_results("alpha", "c1")->changed_files, want);
  // The same set in another order is a retry of the same cycle.
  EXPECT_FALSE(stack.service->ingest_cycle("alpha", parse_cycle_body(cycle_with(json::array({"src/a.c", "docs/x.md", "src/b.c"})).dump())).created);
}

TEST(ChangedFilesRequest, EmptyOrNullOrAbsentMeansNoneAndHashesAsBefore) {
  const json plain = json::parse(R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":1}]})");
  const std::string before = hash_of(plain);
  for (const json& files : {json::array(), json(nullptr)}) {
    const CycleRequest request = parse_cycle_body(cycle_with(files).dump());
    EXPECT_TRUE(request.changed_files.empty());
    EXPECT_EQ(hash_of(cycle_with(files)), before);
    EXPECT_TRUE(parse_prioritize_body(prioritize_with(files).dump()).changed_files.empty());
  }
}

TEST(ChangedFilesRequest, DifferentChangedFilesHashDifferentlyAndTheSameSetHashesAlike) {
  const std::string a = hash_of(cycle_with(json::array({"x.c", "y.c"})));
  const std::string same = hash_of(cycle_with(json::array({"y.c", "x.c", "x.c"})));
  const std::string other = hash_of(cycle_with(json::array({"x.c"})));
  const std::string none = hash_of(cycle_with(json::array()));
  EXPECT_EQ(a, same);
  EXPECT_NE(a, other);
  EXPECT_NE(a, none);
  EXPECT_NE(other, none);
}

TEST(ResultFileRequest, IsReadAndIsPartOfTheContent) {
  const json body = json::parse(R"({"cycle":"c1","results":[
      {"test":"a","verdict":"passed","duration":1,"file":"tests/test_a.py"},
      {"test":"b","verdict":"failed","duration":1,"file":null},
      {"test":"c","verdict":"passed","duration":1}]})");
  const CycleRequest parsed = parse_cycle_body(body.dump());
  EXPECT_EQ(parsed.results[0].file, "tests/test_a.py");
  EXPECT_TRUE(parsed.results[1].file.empty());
  EXPECT_TRUE(parsed.results[2].file.empty());

  json without = body;
  without["results"][0].erase("file");
  EXPECT_NE(hash_of(without), hash_of(body));
  json moved = body;
  moved["results"][0]["file"] = "tests/test_b.py";
  EXPECT_NE(hash_of(moved), hash_of(body));
}

TEST(ResultFileRequest, BadFilesAreRefusedNamingTheResult) {
  const std::string long_path(kMaxFilePathBytes + 1, 'x');
  for (const auto& [file, message] : std::vector<std::pair<json, std::string>>{
           {json(""), "results[5].file must be 1 to 4096 bytes of valid UTF-8"},
           {json(long_path), "results[5].file must be 1 to 4096 bytes of valid UTF-8"},
           {json(12), "results[5].file must be a string"},
           {json::array({"a"}), "results[5].file must be a string"},
       }) {
    json body = json::parse(R"({"cycle":"c1","results":[]})");
    for (int i = 0; i < 6; ++i)
      body["results"].push_back({{"test", std::string("t").append(std::to_string(i))}, {"verdict", "passed"}, {"duration", 1}});
    body["results"][5]["file"] = file;
    SCOPED_TRACE(file.dump());
    expect_cycle_refused(body, message);
  }
}

TEST(ChangedFilesService, ABadBodyStoresNothing) {
  qprio::testing::ServerStack stack;
  const json body = cycle_with(json::array({"a", "b", "c", ""}));
  EXPECT_EQ(api_error_of([&] { stack.service->ingest_cycle("alpha", parse_cycle_body(body.dump())); }).status(), 400);
  EXPECT_FALSE(stack.store->project_exists("alpha"));
  const json prioritize = prioritize_with(json::array({"a", 1}));
  EXPECT_EQ(api_error_of([&] { stack.service->rank("alpha", parse_prioritize_body(prioritize.dump())); }).status(), 400);
  EXPECT_FALSE(stack.store->project_exists("alpha"));
}

// The change evidence is stored as a checkpoint every kEvidenceCheckpointCycles cycles that taught it,
// the cycles in between as a log on their rows: what a load rebuilds equals what was learned, exactly.
TEST(ChangedFilesService, TheEvidenceCheckpointPlusItsLogRestoresExactlyTheLearnedEvidence) {
  qprio::testing::ServerStack stack;
  const int cycles = static_cast<int>(kEvidenceCheckpointCycles) + 7;
  for (int c = 0; c < cycles; ++c) {
    std::vector<tcp::TestResult> results;
    for (int t = 0; t < 12; ++t) {
      // Learned in an order that is not the name order: ids and names disagree.
      const std::string name = std::string(t % 2 == 0 ? "z" : "a").append(std::to_string(t));
      results.push_back(qprio::testing::result(name, (c + t) % 5 == 0 ? tcp::Verdict::failed : tcp::Verdict::passed));
    }
    CycleRequest request = qprio::testing::cycle_request(std::string("c").append(std::to_string(c)), std::move(results));
    request.changed_files = {std::string("src/m").append(std::to_string(c % 4)).append(".c"), "lib/common.h"};
    stack.service->ingest_cycle("p", request);
  }
  const auto state = stack.store->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->change_evidence_seq, kEvidenceCheckpointCycles);
  EXPECT_EQ(state->change_log.size(), 7u);
  EXPECT_FALSE(state->model->change_evidence.empty());

  const ProjectModelPtr live = stack.cache->get("p");
  ASSERT_TRUE(live);
  const ProjectModel loaded = project_model_from(*state);
  EXPECT_EQ(loaded.evidence_pending, 7u);
  EXPECT_TRUE(loaded.prioritizer.change_evidence() == live->prioritizer.change_evidence());
  EXPECT_FALSE(loaded.prioritizer.change_evidence().empty());
  std::vector<std::string> names;
  live->prioritizer.for_each_history([&](std::string_view name, const tcp::TestHistory&) { names.emplace_back(name); });
  for (const auto& name : names) EXPECT_EQ(loaded.prioritizer.id_of(name), live->prioritizer.id_of(name)) << name;
  const tcp::ChangeSet changes(std::vector<std::string>{"src/m1.c"});
  EXPECT_EQ(loaded.prioritizer.rank(names, loaded.prioritizer.histories_of(names), changes),
            live->prioritizer.rank(names, live->prioritizer.histories_of(names), changes));
}

}  // namespace
}  // namespace qprio::server
