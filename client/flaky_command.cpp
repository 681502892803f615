// `qprio flaky`: the project's flaky tests as qpriod sees them (GET .../flaky), one id per line for a
// CI job to feed a runner's deselect or allowed-failure list, or the server's JSON. Like prioritize it
// never breaks the build: with qpriod unreachable or failing it warns, prints an empty list and exits 0
// (--strict exits 1 instead).
#include <iostream>
#include <string>

#include "client/api_client.h"
#include "client/command.h"

namespace qprio::client {

namespace {

struct FlakyOptions {
  std::string server;
  std::string project;
  std::string token;
  std::string format = "lines";
  std::size_t window = 0;  // 0: the server's default
  double timeout = 5.0;
  bool strict = false;
};

// The test ids of the answer, checked: an array of objects with a string "test".
std::vector<std::string> checked_tests(const nlohmann::json& answer) {
  if (!answer.is_object() || !answer.contains("tests") || !answer["tests"].is_array())
    throw ApiCallError("qprio server's answer has no \"tests\" array", 200);
  std::vector<std::string> tests;
  for (const nlohmann::json& t : answer["tests"]) {
    if (!t.is_object() || !t.contains("test") || !t["test"].is_string())
      throw ApiCallError("qprio server's \"tests\" holds an entry without a test name", 200);
    tests.push_back(t["test"].get<std::string>());
  }
  return tests;
}

int run_flaky(const FlakyOptions& options) {
  const bool json_format = options.format == "json";
  const auto fall_back = [&](const std::string& why) {
    std::cerr << "qprio: " << (options.strict ? "error: " : "warning: ") << why;
    if (options.strict) {
      std::cerr << "\n";
      return 1;
    }
    std::cerr << "; printing no flaky tests\n";
    if (json_format) {
      nlohmann::json fallback = {{"tests", nlohmann::json::array()}, {"fallback", true}, {"warning", why}};
      if (!options.project.empty()) fallback["project"] = options.project;
      std::cout << fallback.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    }
    return 0;
  };
  if (options.server.empty()) return fall_back("no server given (--server or QPRIO_SERVER)");
  if (options.project.empty()) return fall_back("no project given (--project or QPRIO_PROJECT)");
  nlohmann::json answer;
  std::vector<std::string> tests;
  try {
    ApiClient api(ServerConfig{options.server, options.token, options.timeout});
    std::string path = "/api/v1/projects/" + url_encode(options.project) + "/flaky";
    if (options.window > 0) path += "?window=" + std::to_string(options.window);
    answer = api.get(path).body;
    tests = checked_tests(answer);
  } catch (const ApiCallError& e) {
    return fall_back(e.what());
  } catch (const std::invalid_argument& e) {
    return fall_back(e.what());
  }
  if (json_format) {
    std::cout << answer.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else {
    for (const std::string& t : tests) std::cout << t << "\n";
  }
  return 0;
}

}  // namespace

Command add_flaky_command(CLI::App& parent) {
  auto options = std::make_shared<FlakyOptions>();
  Command command;
  CLI::App* app = parent.add_subcommand("flaky", "Print the project's flaky tests (failed and passed on the same code)");
  app->add_option("--server", options->server, "qpriod URL, e.g. http://qprio.internal:8080")->envname("QPRIO_SERVER");
  app->add_option("--project", options->project, "Project name")->envname("QPRIO_PROJECT");
  app->add_option("--window", options->window, "Look at this many newest cycles (1..10000; the server's default 100)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{10000}));
  app->add_option("--format", options->format, "lines (one test id per line) or json (the server's answer)")
      ->capture_default_str()
      ->check(CLI::IsMember({"lines", "json"}));
  app->add_option("--timeout", options->timeout, "Seconds to wait for the server")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--token", options->token, "API token")->envname("QPRIO_TOKEN");
  app->add_flag("--strict", options->strict, "Fail (exit 1) instead of printing an empty list when qpriod fails");
  command.app = app;
  command.run = [options] { return run_flaky(*options); };
  return command;
}

}  // namespace qprio::client
