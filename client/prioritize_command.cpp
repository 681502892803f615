// `qprio prioritize`: asks qpriod for the order of a cycle's tests and prints it for the runner.
// When qpriod cannot answer, it prints the tests as given so the CI job still runs all of them.
#include <algorithm>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "client/api_client.h"
#include "client/command.h"
#include "client/duration_text.h"
#include "client/order_format.h"
#include "client/test_id.h"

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
  double timeout = 5.0;
  bool strict = false;
};

// One test per line; blank lines and surrounding whitespace (CR included) dropped, repeats once.
std::vector<std::string> read_test_list(std::istream& in) {
  std::vector<std::string> tests;
  std::unordered_set<std::string> seen;
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    const std::size_t last = line.find_last_not_of(" \t\r");
    std::string test = line.substr(first, last - first + 1);
    if (seen.insert(test).second) tests.push_back(std::move(test));
  }
  return tests;
}

// The server's order, checked: strings only, and exactly the listed tests when a list was given.
std::vector<std::string> checked_order(const nlohmann::json& answer, const std::vector<std::string>* listed) {
  if (!answer.is_object() || !answer.contains("order") || !answer["order"].is_array())
    throw ApiError("qprio server's answer has no \"order\" array", 200);
  std::vector<std::string> order;
  order.reserve(answer["order"].size());
  for (const nlohmann::json& item : answer["order"]) {
    if (!item.is_string()) throw ApiError("qprio server's \"order\" holds a non-string entry", 200);
    order.push_back(item.get<std::string>());
  }
  if (listed != nullptr) {
    std::vector<std::string> a = order, b = *listed;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) throw ApiError("qprio server's order is not a permutation of the listed tests", 200);
  }
  return order;
}

std::size_t selected_prefix(const nlohmann::json& answer, std::size_t size, bool budgeted) {
  if (!budgeted) return size;
  if (!answer.contains("selected") || !answer["selected"].is_number_unsigned()) {
    std::cerr << "qprio: warning: the server did not apply the time budget (no \"selected\"); printing every test\n";
    return size;
  }
  return std::min<std::size_t>(answer["selected"].get<std::size_t>(), size);
}

int run_prioritize(const PrioritizeOptions& options) {
  const std::optional<OrderFormat> format = parse_order_format(options.format);
  if (!format)
    throw UsageError("--format must be lines, json, gtest-filter, ctest-regex, pytest or maven, not '" +
                     options.format + "'");
  const std::optional<IdFormat> ids_format = parse_id_format(options.id_format);
  if (!ids_format)
    throw UsageError("--id-format must be canonical, pytest, gtest or ctest, not '" + options.id_format + "'");
  std::optional<double> budget;
  if (!options.time_budget.empty()) {
    budget = parse_duration_seconds(options.time_budget);
    if (!budget) throw UsageError("--time-budget must look like 90s, 10m, 1h or 1h30m, not '" + options.time_budget + "'");
  }
  if (!(options.timeout > 0)) throw UsageError("--timeout must be a positive number of seconds");

  std::optional<std::vector<std::string>> listed;
  if (!options.tests_from.empty()) {
    if (options.tests_from == "-") {
      listed = read_test_list(std::cin);
    } else {
      std::ifstream in(options.tests_from);
      if (!in) throw UsageError("--tests-from: cannot read " + options.tests_from);
      listed = read_test_list(in);
    }
  }
  const FileExists exists = file_exists_under(".");
  const std::optional<std::string> cycle =
      options.cycle.empty() ? std::nullopt : std::optional<std::string>(options.cycle);

  const auto fall_back = [&](const std::string& why) {
    std::cerr << "qprio: " << (options.strict ? "error: " : "warning: ") << why;
    if (options.strict) {
      std::cerr << "\n";
      return 1;
    }
    std::cerr << (listed ? "; printing the listed tests in their given order\n" : "; printing no order\n");
    const std::vector<std::string> input = listed ? *listed : std::vector<std::string>{};
    if (*format == OrderFormat::json) {
      nlohmann::json fallback = {{"order", input}, {"fallback", true}, {"warning", why}};
      if (!options.project.empty()) fallback["project"] = options.project;
      std::cout << fallback.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    } else if (*format == OrderFormat::ctest_regex && !ctest_regex_fits_cmake(input)) {
      std::cerr << "qprio: warning: the listed tests make a regex too big for ctest -R; printing none\n";
    } else {
      std::cout << render_order(*format, input, *ids_format, exists);
    }
    return 0;
  };

  if (options.server.empty()) return fall_back("no server given (--server or QPRIO_SERVER)");
  if (options.project.empty()) return fall_back("no project given (--project or QPRIO_PROJECT)");
  if (listed && listed->empty()) {
    // Nothing to rank: asking the server would only cost a round trip.
    if (*format == OrderFormat::json) std::cout << nlohmann::json({{"order", nlohmann::json::array()}}).dump(2) << "\n";
    return 0;
  }

  nlohmann::json answer;
  std::vector<std::string> order;
  try {
    ApiClient api(ServerConfig{options.server, options.token, options.timeout});
    answer = listed ? api.prioritize(options.project, *listed, cycle, budget).body
                    : api.prioritize_known(options.project, cycle, budget).body;
    order = checked_order(answer, listed ? &*listed : nullptr);
  } catch (const ApiError& e) {
    return fall_back(e.what());
  } catch (const std::invalid_argument& e) {
    return fall_back(e.what());
  }

  if (*format == OrderFormat::json) {
    std::cout << answer.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return 0;
  }
  order.resize(selected_prefix(answer, order.size(), budget.has_value()));
  if (*format == OrderFormat::ctest_regex && !ctest_regex_fits_cmake(order)) {
    // ctest would refuse the regex and run nothing; an empty -R runs everything instead.
    std::cerr << "qprio: warning: " << order.size()
              << " tests make a regex too big for ctest -R; printing none, so ctest runs all tests\n";
    return options.strict ? 1 : 0;
  }
  std::cout << render_order(*format, order, *ids_format, exists);
  return 0;
}

}  // namespace

Command add_prioritize_command(CLI::App& parent) {
  auto options = std::make_shared<PrioritizeOptions>();
  Command command;
  CLI::App* app = parent.add_subcommand("prioritize", "Print the order in which to run a cycle's tests");
  app->add_option("--server", options->server, "qpriod URL, e.g. http://qprio.internal:8080")->envname("QPRIO_SERVER");
  app->add_option("--project", options->project, "Project name")->envname("QPRIO_PROJECT");
  app->add_option("--cycle", options->cycle, "This CI run's id, so qpriod can score its order later");
  app->add_option("--tests-from", options->tests_from, "File with one test id per line, or - for stdin");
  app->add_option("--format", options->format, "lines, json, gtest-filter, ctest-regex, pytest or maven")
      ->capture_default_str();
  app->add_option("--time-budget", options->time_budget, "Print only the prefix expected to fit, e.g. 90s, 10m, 1h");
  app->add_option("--timeout", options->timeout, "Seconds to wait for the server")->capture_default_str();
  app->add_option("--token", options->token, "API token")->envname("QPRIO_TOKEN");
  app->add_option("--id-format", options->id_format, "Test ids: canonical, pytest, gtest or ctest")
      ->capture_default_str();
  app->add_flag("--strict", options->strict, "Fail (exit 1) instead of printing the given order when qpriod fails");
  command.app = app;
  command.run = [options] { return run_prioritize(*options); };
  return command;
}

}  // namespace qprio::client
