// `qprio prioritize`: asks qpriod for the order of a cycle's tests and prints it for the runner.
// When qpriod cannot answer, it prints the tests as given so the CI job still runs all of them;
// no output of it ever selects zero tests while tests exist. With --shards N --shard K it prints job
// K's share of the server's balanced split, or without a server a split by a stable hash of each test
// id, so N jobs together run every test exactly once either way.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "client/api_client.h"
#include "client/budget_fill.h"
#include "client/change_options.h"
#include "client/command.h"
#include "client/ctest_cost.h"
#include "client/duration_text.h"
#include "client/order_format.h"
#include "client/test_id.h"
#include "core/tcp/shards.h"

namespace qprio::client {

namespace {

struct PrioritizeOptions {
  std::string server;
  std::string project;
  std::string cycle;
  std::string tests_from;
  std::string format = "lines";
  std::string time_budget;
  std::string token;
  std::string id_format = "canonical";
  std::string ctest_cost_file;
  double timeout = 5.0;
  bool strict = false;
  std::size_t shards = 0;  // 0: not sharded; else with `shard` (1-based)
  std::size_t shard = 0;
  ChangeOptions changes;
};

// The tests of shard `k` (0-based) of `n` in the server's answer, checked: exactly n shards of
// strings, none twice, all of them from the order.
std::vector<std::string> checked_shard(const nlohmann::json& answer, const std::vector<std::string>& order,
                                       std::size_t n, std::size_t k) {
  if (!answer.contains("shards") || !answer["shards"].is_array() || answer["shards"].size() != n)
    throw ApiCallError("qprio server's answer has no \"shards\" array of " + std::to_string(n) +
                           " entries (a qpriod older than shards?)",
                       200);
  const std::unordered_set<std::string> in_order(order.begin(), order.end());
  std::unordered_set<std::string> dealt;
  std::vector<std::string> mine;
  for (std::size_t i = 0; i < n; ++i) {
    const nlohmann::json& shard = answer["shards"][i];
    if (!shard.is_object() || !shard.contains("tests") || !shard["tests"].is_array())
      throw ApiCallError("qprio server's shard " + std::to_string(i + 1) + " has no \"tests\" array", 200);
    for (const nlohmann::json& item : shard["tests"]) {
      if (!item.is_string()) throw ApiCallError("qprio server's shards hold a non-string entry", 200);
      const std::string& test = item.get_ref<const std::string&>();
      if (!in_order.count(test) || !dealt.insert(test).second)
        throw ApiCallError("qprio server's shards are not a split of its order", 200);
      if (i == k) mine.push_back(test);
    }
  }
  return mine;
}

// What selects no test at all: a regex no test name matches (names are never empty), a filter that
// excludes everything.
constexpr const char* kCtestRunNone = "^$";
constexpr const char* kGtestRunNone = "-*";

// One test per line; blank lines and surrounding whitespace (CR included) dropped, repeats once.
// ctest/gtest ids lose gtest_discover_tests' "  # GetParam() = ..." comment, which holds pointer
// bytes that change with every link.
std::vector<std::string> read_test_list(std::istream& in, IdFormat format) {
  std::vector<std::string> tests;
  std::unordered_set<std::string> seen;
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    const std::size_t last = line.find_last_not_of(" \t\r");
    std::string test = line.substr(first, last - first + 1);
    if (format == IdFormat::gtest) test = strip_gtest_param_comment(test);
    if (seen.insert(test).second) tests.push_back(std::move(test));
  }
  return tests;
}

// The server's order, checked: strings only, and exactly the listed tests when a list was given.
std::vector<std::string> checked_order(const nlohmann::json& answer, const std::vector<std::string>* listed) {
  if (!answer.is_object() || !answer.contains("order") || !answer["order"].is_array())
    throw ApiCallError("qprio server's answer has no \"order\" array", 200);
  std::vector<std::string> order;
  order.reserve(answer["order"].size());
  for (const nlohmann::json& item : answer["order"]) {
    if (!item.is_string()) throw ApiCallError("qprio server's \"order\" holds a non-string entry", 200);
    order.push_back(item.get<std::string>());
  }
  if (listed != nullptr) {
    std::vector<std::string> a = order, b = *listed;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) throw ApiCallError("qprio server's order is not a permutation of the listed tests", 200);
  }
  return order;
}

// Expected durations from the project's newest cycles (qpriod's own estimate is the median of a
// test's last three durations). Throws ApiCallError when the daemon cannot tell.
RecentDurations fetch_recent_durations(ApiClient& api, const std::string& project) {
  const std::string base = "/api/v1/projects/" + url_encode(project);
  const nlohmann::json evaluation = api.get(base + "/evaluation?limit=5").body;
  if (!evaluation.is_object() || !evaluation.contains("cycles") || !evaluation["cycles"].is_array())
    throw ApiCallError("qprio server's evaluation answer has no \"cycles\"", 200);
  std::vector<std::unordered_map<std::string, double>> cycles;
  const nlohmann::json& list = evaluation["cycles"];
  for (auto it = list.rbegin(); it != list.rend(); ++it) {  // newest first
    if (!it->is_object() || !it->contains("cycle") || !(*it)["cycle"].is_string()) continue;
    const nlohmann::json cycle = api.get(base + "/cycles/" + url_encode((*it)["cycle"].get<std::string>())).body;
    std::unordered_map<std::string, double> durations;
    if (cycle.contains("results") && cycle["results"].is_array())
      for (const nlohmann::json& r : cycle["results"]) {
        if (!r.is_object() || !r.contains("test") || !r["test"].is_string() || !r.contains("duration") ||
            !r["duration"].is_number() || r.value("verdict", "") == "skipped")
          continue;
        durations.emplace(r["test"].get<std::string>(), r["duration"].get<double>());
      }
    cycles.push_back(std::move(durations));
  }
  return expected_durations(cycles);
}

std::string seconds_text(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g s", s);
  return buffer;
}

int run_prioritize(const PrioritizeOptions& options) {
  if ((options.shards == 0) != (options.shard == 0)) throw UsageError("--shards and --shard go together");
  if (options.shard > options.shards)
    throw UsageError("--shard must be in 1..--shards (" + std::to_string(options.shards) + "), got " +
                     std::to_string(options.shard));
  const std::optional<std::size_t> shards =
      options.shards > 0 ? std::optional<std::size_t>(options.shards) : std::nullopt;
  // Both validated by CLI11 against the same tables.
  const OrderFormat format = parse_order_format(options.format).value_or(OrderFormat::lines);
  const IdFormat ids_format = parse_id_format(options.id_format).value_or(IdFormat::canonical);
  std::optional<double> budget;
  if (!options.time_budget.empty()) budget = parse_duration_seconds(options.time_budget);  // validated by CLI11

  if (options.tests_from == "-" && options.changes.changed_files == "-")
    throw UsageError("--tests-from and --changed-files cannot both read standard input");

  std::optional<std::vector<std::string>> listed;
  if (!options.tests_from.empty()) {
    if (options.tests_from == "-") {
      listed = read_test_list(std::cin, ids_format);
    } else {
      std::ifstream in(options.tests_from);
      if (!in) throw UsageError("--tests-from: cannot read " + options.tests_from);
      listed = read_test_list(in, ids_format);
    }
  }
  // ctest names of value-parameterised GoogleTest tests hold bytes that change with each build: qpriod
  // gets stable ids, the runner gets its own names back.
  std::unordered_map<std::string, std::string> runner_name;
  if (listed && ids_format == IdFormat::ctest) {
    CtestIdNormalizer normalize;
    for (std::string& test : *listed) {
      std::string id = normalize(test);
      if (id != test) runner_name.emplace(id, test);
      test = std::move(id);
    }
  }
  const auto for_runner = [&](std::vector<std::string> ids) {
    for (std::string& id : ids)
      if (const auto it = runner_name.find(id); it != runner_name.end()) id = it->second;
    return ids;
  };
  // No file system: an id must not depend on the directory qprio runs in.
  const FileExists no_file_system;
  const std::optional<std::string> cycle =
      options.cycle.empty() ? std::nullopt : std::optional<std::string>(options.cycle);

  // Prints `tests` for the runner; an output that would select nothing (or that the runner cannot
  // take) becomes one that runs everything, with a warning.
  const auto emit = [&](const std::vector<std::string>& ids) {
    const std::vector<std::string> tests = for_runner(ids);
    if (shards && tests.empty()) {
      // An empty share is this job's correct answer (more jobs than tests): the run-everything fallbacks
      // below would run every test in this job too.
      std::cerr << "qprio: warning: shard " << options.shard << " of " << options.shards << " has no tests\n";
      if (format == OrderFormat::ctest_regex) std::cout << kCtestRunNone << "\n";
      if (format == OrderFormat::gtest_filter) std::cout << kGtestRunNone << "\n";
      return;
    }
    if (!options.ctest_cost_file.empty() && !tests.empty()) {
      try {
        const CostMerge merge = write_ctest_cost_file(options.ctest_cost_file, tests);
        if (!merge.unorderable.empty())
          std::cerr << "qprio: warning: " << merge.unorderable.size()
                    << " test names contain blanks, which ctest's cost file cannot hold; ctest starts them in its"
                    << " own order (first: " << merge.unorderable.front() << ")\n";
      } catch (const std::runtime_error& e) {
        std::cerr << "qprio: warning: " << e.what() << "; ctest starts the tests in its own order\n";
      }
    }
    if (format == OrderFormat::ctest_regex && (tests.empty() || !ctest_regex_fits_cmake(tests))) {
      if (!tests.empty())
        std::cerr << "qprio: warning: " << tests.size()
                  << " tests make a regex too big for ctest -R; printing '" << kCtestRunAll
                  << "', so ctest runs every test\n";
      std::cout << kCtestRunAll << "\n";
      return;
    }
    if (format == OrderFormat::gtest_filter && (tests.empty() || !gtest_filter_fits_argument(tests))) {
      if (!tests.empty())
        std::cerr << "qprio: warning: " << tests.size() << " tests make a --gtest_filter longer than one "
                  << "command-line argument may be (128 KiB); printing '" << kGtestRunAll
                  << "', so GoogleTest runs every test\n";
      std::cout << kGtestRunAll << "\n";
      return;
    }
    std::cout << render_order(format, tests, ids_format, no_file_system);
  };

  const auto fall_back = [&](const std::string& why) {
    std::cerr << "qprio: " << (options.strict ? "error: " : "warning: ") << why;
    if (options.strict) {
      std::cerr << "\n";
      return 1;
    }
    const bool sharded = options.shards > 0;
    if (!listed)
      std::cerr << "; printing no order\n";
    else if (sharded)
      std::cerr << "; printing shard " << options.shard << " of " << options.shards
                << " of the listed tests (split by a hash of each test id, so the " << options.shards
                << " jobs together run every test once) in their given order\n";
    else
      std::cerr << "; printing the listed tests in their given order\n";
    std::vector<std::string> input;
    if (listed) {
      for (const std::string& test : *listed)
        if (!sharded || tcp::stable_shard(test, options.shards) == options.shard - 1) input.push_back(test);
    }
    if (format == OrderFormat::json) {
      nlohmann::json fallback = {{"order", input}, {"fallback", true}, {"warning", why}};
      if (!options.project.empty()) fallback["project"] = options.project;
      if (sharded) fallback["shard"] = {{"index", options.shard}, {"of", options.shards}};
      std::cout << fallback.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else {
      emit(input);
    }
    return 0;
  };

  if (options.server.empty()) return fall_back("no server given (--server or QPRIO_SERVER)");
  if (options.project.empty()) return fall_back("no project given (--project or QPRIO_PROJECT)");
  if (listed && listed->empty()) {
    // Nothing to rank: asking the server would only cost a round trip.
    if (format == OrderFormat::json) {
      nlohmann::json empty = {{"order", nlohmann::json::array()}};
      if (shards) empty["shard"] = {{"index", options.shard}, {"of", options.shards}, {"expected_seconds", 0.0}};
      std::cout << empty.dump(2) << "\n";
    }
    else emit({});
    return 0;
  }

  nlohmann::json answer;
  std::vector<std::string> order;
  std::size_t ranked = 0;  // tests in the server's order (before taking this job's shard)
  std::optional<ApiClient> api;
  try {
    api.emplace(ServerConfig{options.server, options.token, options.timeout});
    // Sharded, the budget is each job's: the server selects what fits all of them and deals it out.
    const std::optional<double> asked =
        budget && shards ? std::optional<double>(*budget * static_cast<double>(*shards)) : budget;
    // After the checks above: git runs only when its answer can be sent.
    const std::optional<std::vector<std::string>> changed =
        collect_changed_files(options.changes, options.timeout, std::cerr);
    if (listed) {
      answer = api->prioritize(options.project, *listed, cycle, asked, shards, changed).body;
      order = checked_order(answer, &*listed);
    } else if (changed) {
      // A change list needs the POST: every test the project saw recently first, then that list ranked
      // with the change (no cycle, budget or shards on the first call, so it stores nothing).
      const std::vector<std::string> known =
          checked_order(api->prioritize_known(options.project, std::nullopt, std::nullopt).body, nullptr);
      answer = known.empty() ? api->prioritize_known(options.project, cycle, asked, shards).body
                             : api->prioritize(options.project, known, cycle, asked, shards, changed).body;
      order = checked_order(answer, known.empty() ? nullptr : &known);
    } else {
      answer = api->prioritize_known(options.project, cycle, asked, shards).body;
      order = checked_order(answer, nullptr);
    }
    ranked = order.size();
    if (shards) {
      std::vector<std::string> mine = checked_shard(answer, order, *shards, options.shard - 1);
      const double expected = answer["shards"][options.shard - 1].value("expected_seconds", 0.0);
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
      answer["shard"] = {{"index", options.shard}, {"of", *shards}, {"expected_seconds", expected}};
      order = std::move(mine);
    }
  } catch (const ApiCallError& e) {
    return fall_back(e.what());
  } catch (const std::invalid_argument& e) {
    return fall_back(e.what());
  }

  const std::size_t unknown = answer.value("unknown_tests", std::size_t{0});
  const long long model_version = answer.value("model_version", 0LL);
  if (ranked > 0 && unknown == ranked && model_version > 0)
    std::cerr << "qprio: warning: none of the " << ranked << " requested tests is known to project "
              << options.project << ", which has history; were its cycles recorded with another --id-format? "
              << "(record and prioritize must use the same one)\n";

  if (format == OrderFormat::json) {
    std::cout << answer.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return 0;
  }
  if (budget && !shards) {
    try {
      const RecentDurations durations = fetch_recent_durations(*api, options.project);
      const BudgetFill fill = fill_budget(order, durations.expected, durations.unknown_seconds, *budget);
      if (fill.forced_first)
        std::cerr << "qprio: warning: the time budget (" << seconds_text(*budget)
                  << ") is below the expected time of every test; selecting the first one (" << order.front()
                  << ", " << seconds_text(fill.expected_seconds) << ") so the run is not empty\n";
      order = fill.selected;
    } catch (const ApiCallError& e) {
      // No durations: qpriod's own selection, the prefix of its order that fits (at least one test).
      std::cerr << "qprio: warning: " << e.what() << "; using qpriod's prefix selection for the time budget\n";
      std::size_t selected = order.size();
      if (answer.contains("selected") && answer["selected"].is_number_unsigned())
        selected = std::min<std::size_t>(answer["selected"].get<std::size_t>(), order.size());
      order.resize(std::max<std::size_t>(selected, 1));
    }
  }
  emit(order);
  return 0;
}

template <typename Enum>
std::vector<std::string> names_of(const std::vector<std::pair<std::string, Enum>>& table) {
  std::vector<std::string> names;
  for (const auto& [name, value] : table) names.push_back(name);
  return names;
}

CLI::Validator duration_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (parse_duration_seconds(text)) return {};
        return "must look like 90s, 10m, 1h30m, 500ms or a number of seconds (0 allowed), not '" + text + "'";
      },
      "DURATION");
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
  app->add_option("--time-budget", options->time_budget,
                  "Select tests in priority order whose expected durations sum to at most this: 90s, 10m, 500ms, 0")
      ->check(duration_validator());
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
  command.run = [options] { return run_prioritize(*options); };
  return command;
}

}  // namespace qprio::client
