// `qprio prioritize`: asks qpriod for the order of a cycle's tests and prints it for the runner.
// qpriod decides what runs: with a subset (--time-budget, --confidence) or a full run it answers the
// selected tests first and how many they are, and order[:selected] is what is printed. When qpriod
// cannot answer, it prints the tests as given so the CI job still runs all of them; no output of it
// ever selects zero tests while tests exist. With --shards N --shard K it prints job K's share of the
// server's balanced split, or without a server a split by a stable hash of each test id, so N jobs
// together run every test exactly once either way.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "client/api_client.h"
#include "client/change_options.h"
#include "client/command.h"
#include "client/ctest_cost.h"
#include "client/git_changes.h"
#include "client/order_format.h"
#include "client/prioritize_answer.h"
#include "client/subset_request.h"
#include "client/test_id.h"
#include "client/test_list.h"
#include "core/tcp/shards.h"

namespace qprio::client {

namespace {

struct PrioritizeOptions {
  std::string server;
  std::string project;
  std::string cycle;
  std::string tests_from;
  std::string format = "lines";
  std::string time_budget;  // a duration or a share ("20%"), validated by CLI11
  std::string confidence;   // "90%" or "0.9", validated by CLI11
  std::string full_every;   // 0..100000, validated by CLI11
  std::string token;
  std::string id_format = "canonical";
  std::string ctest_cost_file;
  double timeout = 5.0;
  bool strict = false;
  std::size_t shards = 0;  // 0: not sharded; else with `shard` (1-based)
  std::size_t shard = 0;
  ChangeOptions changes;
};

// What selects no test at all: a regex no test name matches (names are never empty), a filter that
// excludes everything.
constexpr const char* kCtestRunNone = "^$";
constexpr const char* kGtestRunNone = "-*";

// The subset asked for: the flags, then QPRIO_FULL and the commit message (read only when `ask_git`:
// git runs only when its answer can be sent; a git failure is simply no full run).
SubsetRequest subset_request(const PrioritizeOptions& options, bool ask_git) {
  SubsetRequest subset;
  if (!options.time_budget.empty()) {
    const TimeBudgetText budget = parse_time_budget(options.time_budget).value_or(TimeBudgetText{});
    subset.time_budget = budget.seconds;
    subset.time_share = budget.share;
  }
  if (!options.confidence.empty()) subset.confidence = parse_share(options.confidence, true);
  if (!options.full_every.empty()) subset.full_every = parse_full_every(options.full_every);
  std::optional<std::string> message;
  const char* qprio_full = std::getenv("QPRIO_FULL");
  if (ask_git && !full_run_reason(qprio_full, std::nullopt)) message = git_commit_message({}, git_timeout(options.timeout));
  subset.full_reason = full_run_reason(qprio_full, message);
  return subset;
}

class PrioritizeRun {
 public:
  explicit PrioritizeRun(const PrioritizeOptions& options)
      : options_(options),
        format_(parse_order_format(options.format).value_or(OrderFormat::lines)),  // both validated by CLI11
        ids_format_(parse_id_format(options.id_format).value_or(IdFormat::canonical)) {
    if (options.shards > 0) shards_ = options.shards;
    if (!options.cycle.empty()) cycle_ = options.cycle;
  }

  int run();

 private:
  void read_list();
  void emit(const std::vector<std::string>& ids) const;
  int fall_back(const std::string& why) const;
  nlohmann::json ask(const SubsetRequest& subset, std::vector<std::string>& order);
  std::vector<std::string> for_runner(std::vector<std::string> ids) const {
    for (std::string& id : ids)
      if (const auto it = runner_name_.find(id); it != runner_name_.end()) id = it->second;
    return ids;
  }

  const PrioritizeOptions& options_;
  const OrderFormat format_;
  const IdFormat ids_format_;
  std::optional<std::size_t> shards_;
  std::optional<std::string> cycle_;
  std::optional<std::vector<std::string>> listed_;
  // ctest names of value-parameterised GoogleTest tests hold bytes that change with each build: qpriod
  // gets stable ids, the runner gets its own names back.
  std::unordered_map<std::string, std::string> runner_name_;
};

void PrioritizeRun::read_list() {
  if (options_.tests_from.empty()) return;
  TestList list;
  if (options_.tests_from == "-") {
    list = read_test_list(std::cin, ids_format_);
  } else {
    std::ifstream in(options_.tests_from);
    if (!in) throw UsageError("--tests-from: cannot read " + options_.tests_from);
    list = read_test_list(in, ids_format_);
  }
  const std::string source = options_.tests_from == "-" ? "--tests-from (standard input)" : options_.tests_from;
  if (const std::string warning = list.warning(source, ids_format_); !warning.empty())
    std::cerr << "qprio: warning: " << warning << "\n";
  listed_ = std::move(list.tests);
  if (ids_format_ != IdFormat::ctest) return;
  CtestIdNormalizer normalize;
  for (std::string& test : *listed_) {
    std::string id = normalize(test);
    if (id != test) runner_name_.emplace(id, test);
    test = std::move(id);
  }
}

// Prints `ids` for the runner; an output that would select nothing (or that the runner cannot take)
// becomes one that runs everything, with a warning.
void PrioritizeRun::emit(const std::vector<std::string>& ids) const {
  const std::vector<std::string> tests = for_runner(ids);
  if (shards_ && tests.empty()) {
    // An empty share is this job's correct answer (more jobs than tests): the run-everything fallbacks
    // below would run every test in this job too.
    std::cerr << "qprio: warning: shard " << options_.shard << " of " << options_.shards << " has no tests\n";
    if (format_ == OrderFormat::ctest_regex) std::cout << kCtestRunNone << "\n";
    if (format_ == OrderFormat::gtest_filter) std::cout << kGtestRunNone << "\n";
    return;
  }
  if (!options_.ctest_cost_file.empty() && !tests.empty()) {
    try {
      const CostMerge merge = write_ctest_cost_file(options_.ctest_cost_file, tests);
      if (!merge.unorderable.empty())
        std::cerr << "qprio: warning: " << merge.unorderable.size()
                  << " test names contain blanks, which ctest's cost file cannot hold; ctest starts them in its"
                  << " own order (first: " << merge.unorderable.front() << ")\n";
    } catch (const std::runtime_error& e) {
      std::cerr << "qprio: warning: " << e.what() << "; ctest starts the tests in its own order\n";
    }
  }
  if (format_ == OrderFormat::ctest_regex && (tests.empty() || !ctest_regex_fits_cmake(tests))) {
    if (!tests.empty())
      std::cerr << "qprio: warning: " << tests.size() << " tests make a regex too big for ctest -R; printing '"
                << kCtestRunAll << "', so ctest runs every test\n";
    std::cout << kCtestRunAll << "\n";
    return;
  }
  if (format_ == OrderFormat::gtest_filter && (tests.empty() || !gtest_filter_fits_argument(tests))) {
    if (!tests.empty())
      std::cerr << "qprio: warning: " << tests.size() << " tests make a --gtest_filter longer than one "
                << "command-line argument may be (128 KiB); printing '" << kGtestRunAll
                << "', so GoogleTest runs every test\n";
    std::cout << kGtestRunAll << "\n";
    return;
  }
  // No file system: an id must not depend on the directory qprio runs in.
  std::cout << render_order(format_, tests, ids_format_, FileExists{});
}

// Without an answer every listed test runs (this job's hash share of them when sharded).
int PrioritizeRun::fall_back(const std::string& why) const {
  std::cerr << "qprio: " << (options_.strict ? "error: " : "warning: ") << why;
  if (options_.strict) {
    std::cerr << "\n";
    return 1;
  }
  if (!listed_)
    std::cerr << "; printing no order\n";
  else if (shards_)
    std::cerr << "; printing shard " << options_.shard << " of " << options_.shards
              << " of the listed tests (split by a hash of each test id, so the " << options_.shards
              << " jobs together run every test once) in their given order\n";
  else
    std::cerr << "; printing the listed tests in their given order\n";
  std::vector<std::string> input;
  if (listed_)
    for (const std::string& test : *listed_)
      if (!shards_ || tcp::stable_shard(test, options_.shards) == options_.shard - 1) input.push_back(test);
  if (format_ == OrderFormat::json) {
    nlohmann::json fallback = {{"order", input}, {"fallback", true}, {"warning", why}};
    if (!options_.project.empty()) fallback["project"] = options_.project;
    if (shards_) fallback["shard"] = {{"index", options_.shard}, {"of", options_.shards}};
    std::cout << fallback.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    emit(input);
  }
  return 0;
}

// The server's checked answer; `order` gets its order (the whole request's, not yet a shard's).
nlohmann::json PrioritizeRun::ask(const SubsetRequest& subset, std::vector<std::string>& order) {
  ApiClient api(ServerConfig{options_.server, options_.token, options_.timeout});
  // Sharded, a time budget is each job's: the server selects what fits all of them and deals it out.
  const nlohmann::json fields = subset_fields(subset, shards_.value_or(1));
  // After the checks: git runs only when its answer can be sent.
  const std::optional<std::vector<std::string>> changed =
      collect_changed_files(options_.changes, options_.timeout, std::cerr);
  nlohmann::json answer;
  if (listed_) {
    answer = api.prioritize(options_.project, *listed_, cycle_, fields, shards_, changed).body;
    order = checked_order(answer, &*listed_);
  } else if (changed) {
    // A change list needs the POST: every test the project saw recently first, then that list ranked
    // with the change (no cycle, subset or shards on the first call, so it stores nothing).
    const std::vector<std::string> known =
        checked_order(api.prioritize_known(options_.project, std::nullopt, nlohmann::json::object()).body, nullptr);
    answer = known.empty() ? api.prioritize_known(options_.project, cycle_, fields, shards_).body
                           : api.prioritize(options_.project, known, cycle_, fields, shards_, changed).body;
    order = checked_order(answer, known.empty() ? nullptr : &known);
  } else {
    answer = api.prioritize_known(options_.project, cycle_, fields, shards_).body;
    order = checked_order(answer, nullptr);
  }
  return answer;
}

// This job's shard of the answer: the order becomes the shard's tests, the answer says which shard.
void take_shard(nlohmann::json& answer, std::vector<std::string>& order, std::size_t shards, std::size_t shard) {
  std::vector<std::string> mine = checked_shard(answer, order, shards, shard - 1);
  const double expected = answer["shards"][shard - 1].value("expected_seconds", 0.0);
  answer.erase("shards");
  answer.erase("selected");
  if (answer.contains("new_tests") && answer["new_tests"].is_array()) {
    const std::unordered_set<std::string> in_shard(mine.begin(), mine.end());
    nlohmann::json kept = nlohmann::json::array();
    for (const nlohmann::json& t : answer["new_tests"])
      if (t.is_string() && in_shard.count(t.get<std::string>())) kept.push_back(t);
    answer["new_tests"] = std::move(kept);
  }
  answer["order"] = mine;
  answer["shard"] = {{"index", shard}, {"of", shards}, {"expected_seconds", expected}};
  order = std::move(mine);
}

int PrioritizeRun::run() {
  if ((options_.shards == 0) != (options_.shard == 0)) throw UsageError("--shards and --shard go together");
  if (options_.shard > options_.shards)
    throw UsageError("--shard must be in 1..--shards (" + std::to_string(options_.shards) + "), got " +
                     std::to_string(options_.shard));
  if (!options_.time_budget.empty() && !options_.confidence.empty())
    throw UsageError("--time-budget and --confidence cannot both be given (a subset is one or the other)");
  if (options_.tests_from == "-" && options_.changes.changed_files == "-")
    throw UsageError("--tests-from and --changed-files cannot both read standard input");
  read_list();

  if (options_.server.empty()) return fall_back("no server given (--server or QPRIO_SERVER)");
  if (options_.project.empty()) return fall_back("no project given (--project or QPRIO_PROJECT)");
  if (listed_ && listed_->empty()) {
    // Nothing to rank: asking the server would only cost a round trip.
    if (format_ == OrderFormat::json) {
      nlohmann::json empty = {{"order", nlohmann::json::array()}};
      if (shards_) empty["shard"] = {{"index", options_.shard}, {"of", options_.shards}, {"expected_seconds", 0.0}};
      std::cout << empty.dump(2) << "\n";
    } else {
      emit({});
    }
    return 0;
  }

  const SubsetRequest subset = subset_request(options_, true);
  nlohmann::json answer;
  std::vector<std::string> order;
  std::optional<std::size_t> selected;
  std::size_t ranked = 0;  // tests in the server's order (before taking this job's shard)
  try {
    answer = ask(subset, order);
    ranked = order.size();
    selected = answered_selection(answer, ranked);
    if (shards_) take_shard(answer, order, options_.shards, options_.shard);
  } catch (const ApiCallError& e) {
    return fall_back(e.what());
  } catch (const std::invalid_argument& e) {
    return fall_back(e.what());
  }

  const std::size_t unknown = answer.value("unknown_tests", std::size_t{0});
  if (ranked > 0 && unknown == ranked && answer.value("model_version", 0LL) > 0)
    std::cerr << "qprio: warning: none of the " << ranked << " requested tests is known to project "
              << options_.project << ", which has history; were its cycles recorded with another --id-format? "
              << "(record and prioritize must use the same one)\n";
  if (!selected && subset.any_subset())
    std::cerr << "qprio: warning: qpriod's answer has no \"selected\" (a qpriod older than this subset?); "
              << "printing every test\n";
  if (const std::string line = describe_selection(subset, answer, selected.value_or(ranked), ranked); !line.empty())
    std::cerr << "qprio: " << line << (shards_ ? "; shard " + std::to_string(options_.shard) + " of " +
                                                     std::to_string(options_.shards) + ": " +
                                                     std::to_string(order.size()) + " of them"
                                               : std::string())
              << "\n";
  if (format_ == OrderFormat::json) {
    std::cout << answer.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return 0;
  }
  // order[:selected] runs (sharded, the server dealt out only the selected tests).
  if (selected && !shards_) order.resize(*selected);
  emit(order);
  return 0;
}

template <typename Enum>
std::vector<std::string> names_of(const std::vector<std::pair<std::string, Enum>>& table) {
  std::vector<std::string> names;
  for (const auto& [name, value] : table) names.push_back(name);
  return names;
}

CLI::Validator text_validator(bool (*valid)(const std::string&), const char* expected, const char* name) {
  return CLI::Validator(
      [valid, expected](std::string& text) -> std::string {
        if (valid(text)) return {};
        return std::string("must be ") + expected + ", not '" + text + "'";
      },
      name);
}

// The flags qpriod's subset comes from, each with its environment variable (shared with the plugins).
void add_subset_options(CLI::App& app, std::string& time_budget, std::string& confidence, std::string& full_every) {
  app.add_option("--time-budget", time_budget,
                 "Run only what fits: the selected tests' expected durations sum to at most this (90s, 10m, 500ms, "
                 "0), or this share of the whole suite's expected time (20%)")
      ->envname("QPRIO_TIME_BUDGET")
      ->check(text_validator([](const std::string& t) { return parse_time_budget(t).has_value(); },
                             "a duration (90s, 10m, 1h30m, 500ms, a number of seconds, 0) or a share (20%)",
                             "DURATION|SHARE"));
  app.add_option("--confidence", confidence,
                 "Run the smallest share of the expected time that caught a failure in this share of the project's "
                 "recent failing cycles: 90% or 0.9")
      ->envname("QPRIO_CONFIDENCE")
      ->check(text_validator([](const std::string& t) { return parse_share(t, true).has_value(); },
                             "a share in (0, 100%]: 90% or 0.9", "SHARE"));
  app.add_option("--full-every", full_every, "Every Nth cycle of the project runs everything (0: never)")
      ->envname("QPRIO_FULL_EVERY")
      ->check(text_validator([](const std::string& t) { return parse_full_every(t).has_value(); },
                             "an integer 0..100000", "N"));
}

}  // namespace

Command add_prioritize_command(CLI::App& parent) {
  auto options = std::make_shared<PrioritizeOptions>();
  Command command;
  CLI::App* app = parent.add_subcommand("prioritize", "Print the order in which to run a cycle's tests");
  app->add_option("--server", options->server, "qpriod URL, e.g. http://qprio.internal:8080")->envname("QPRIO_SERVER");
  app->add_option("--project", options->project, "Project name")->envname("QPRIO_PROJECT");
  app->add_option("--cycle", options->cycle, "This CI run's id, so qpriod can score its order later")
      ->envname("QPRIO_CYCLE");
  app->add_option("--tests-from", options->tests_from, "File with one test id per line, or - for stdin");
  app->add_option("--format", options->format, "lines, json, gtest-filter, ctest-regex, pytest or maven")
      ->capture_default_str()
      ->check(CLI::IsMember(names_of(order_format_names())));
  add_subset_options(*app, options->time_budget, options->confidence, options->full_every);
  app->add_option("--timeout", options->timeout, "Seconds to wait for the server")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--token", options->token, "API token")->envname("QPRIO_TOKEN");
  app->add_option("--id-format", options->id_format, "Test ids: canonical, pytest, gtest or ctest")
      ->capture_default_str()
      ->check(CLI::IsMember(names_of(id_format_names())));
  app->add_option("--ctest-cost-file", options->ctest_cost_file,
                  "Also merge the order into ctest's cost file, e.g. build/Testing/Temporary/CTestCostData.txt");
  app->add_option("--shards", options->shards,
                  "Split the order among this many parallel jobs (1..256), balanced by expected duration")
      ->check(CLI::Range(std::size_t{1}, tcp::kMaxShards));
  app->add_option("--shard", options->shard, "Which of the --shards jobs this is (1..N); prints only its tests")
      ->check(CLI::Range(std::size_t{1}, tcp::kMaxShards));
  add_change_options(*app, options->changes);
  app->add_flag("--strict", options->strict,
                "Fail (exit 1) instead of printing the given order when qpriod fails (not for --changed-files or "
                "--changed-since problems: without changes the order is still qpriod's)");
  command.app = app;
  command.run = [options] { return PrioritizeRun(*options).run(); };
  return command;
}

}  // namespace qprio::client
