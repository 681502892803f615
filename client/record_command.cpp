// `qprio record`: JUnit reports in, one cycle posted to qpriod, one summary line out.
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "client/api_client.h"
#include "client/change_options.h"
#include "client/command.h"
#include "client/cycle_upload.h"
#include "client/git_changes.h"
#include "client/junit_report.h"
#include "client/source_file.h"
#include "client/test_id.h"

namespace qprio::client {

namespace {

struct RecordOptions {
  std::string server;
  std::string project;
  std::string cycle;
  std::string revision;
  std::string token;
  std::string id_format = "auto";
  double timeout = 5.0;
  bool strict = false;
  bool no_executed_order = false;
  std::vector<std::string> reports;
  ChangeOptions changes;
};

// The checkout's top level, asked of git only when some report wrote an absolute file (GoogleTest
// under CMake, jest-junit): relative ones (pytest's) need no git.
RepositoryPaths repository_paths(const std::vector<JunitReport>& reports, double timeout) {
  std::error_code ec;
  const std::filesystem::path cwd = std::filesystem::current_path(ec);
  bool absolute = false;
  for (const JunitReport& report : reports)
    for (const JunitCase& c : report.cases)
      if (!c.identity.file.empty() && c.identity.file.front() == '/') absolute = true;
  std::optional<std::filesystem::path> top;
  if (absolute) top = git_top_level(cwd, git_timeout(timeout));
  return RepositoryPaths(top, cwd);
}

// Without --strict a problem is a warning and the job goes on (exit 0); with it, exit 1.
int problem(const RecordOptions& options, const std::string& message) {
  std::cerr << "qprio: " << (options.strict ? "error: " : "warning: ") << message
            << (options.strict ? "" : " (record skipped; exit 0 so the CI job goes on)") << "\n";
  return options.strict ? 1 : 0;
}

int run_record(const RecordOptions& options) {
  // Validated by CLI11; "auto" = per report: pytest node ids for pytest's JUnit, canonical otherwise.
  const std::optional<IdFormat> format = parse_id_format(options.id_format);
  if (options.server.empty()) return problem(options, "no server given (--server or QPRIO_SERVER)");
  if (options.project.empty()) return problem(options, "no project given (--project or QPRIO_PROJECT)");
  if (options.cycle.empty()) return problem(options, "no cycle id given (--cycle)");

  std::vector<JunitReport> reports;
  bool any_report_problem = false;
  for (const std::string& argument : options.reports) {
    std::vector<std::filesystem::path> files;
    try {
      files = expand_report_argument(argument);
    } catch (const ReportWalkError& e) {
      // Some reports may be missing from the cycle; a retry after the cause is fixed must be able
      // to post the complete cycle under the same id, which a partial post now would turn into a 409.
      return problem(options, std::string(e.what()) + "; nothing sent, so a retry can record the complete cycle");
    } catch (const ReportError& e) {
      any_report_problem = true;
      std::cerr << "qprio: " << (options.strict ? "error: " : "warning: ") << e.what() << "\n";
      continue;
    }
    for (const std::filesystem::path& file : files) {
      try {
        reports.push_back(parse_junit_file(file));
        for (const std::string& warning : reports.back().warnings) std::cerr << "qprio: warning: " << warning << "\n";
      } catch (const ReportError& e) {
        any_report_problem = true;
        std::cerr << "qprio: " << (options.strict ? "error: " : "warning: ") << e.what() << "\n";
      }
    }
  }
  if (any_report_problem && options.strict) return 1;
  // No file system: the same report gives the same ids from whatever directory record runs in.
  const RepositoryPaths paths = repository_paths(reports, options.timeout);
  CycleUpload upload = build_cycle_upload(options.cycle, reports, format, FileExists{},
                                          [&](const std::string& file) { return paths.relative(file); });
  if (upload.results == 0) return problem(options, "no test results found in the given reports");
  // Two cycles of one revision that disagree on a test make it flaky (GET .../flaky).
  if (!options.revision.empty()) upload.body["revision"] = options.revision;
  // qpriod scores the order the tests ran in (the reports' testcase order), not the one it served.
  if (!options.no_executed_order) upload.body["executed_order"] = upload.executed_order;
  // A prioritize call with this cycle id already gave qpriod the change; sending it again is harmless.
  if (const auto changed = collect_changed_files(options.changes, options.timeout, std::cerr))
    upload.body["changed_files"] = *changed;

  ApiAnswer answer;
  try {
    ApiClient api(ServerConfig{options.server, options.token, options.timeout});
    answer = api.post_cycle(options.project, upload.body);
  } catch (const ApiCallError& e) {
    return problem(options, e.what());
  } catch (const std::invalid_argument& e) {
    return problem(options, e.what());
  }
  // What the daemon stored (repeats of one test merged into one), not what the reports held.
  const nlohmann::json& stored = answer.body;
  const auto count = [&](const char* key, std::size_t fallback) {
    return stored.is_object() && stored.contains(key) && stored[key].is_number_unsigned() ? stored[key].get<std::size_t>()
                                                                                          : fallback;
  };
  std::cout << "qprio: recorded " << count("tests", upload.results) << " tests (" << count("failures", upload.failures)
            << " failures) for cycle " << options.cycle << " of project " << options.project;
  if (stored.is_object() && stored.contains("model_version"))
    std::cout << ", model version " << stored["model_version"].dump();
  std::cout << "; from " << upload.results << " results in the reports (" << upload.skipped << " skipped, "
            << upload.flaky << " flaky";
  if (upload.results != count("tests", upload.results)) std::cout << "; repeats of one test are merged";
  std::cout << ")";
  if (answer.status == 200) std::cout << " (already recorded, unchanged)";
  std::cout << "\n";
  return 0;
}

}  // namespace

Command add_record_command(CLI::App& parent) {
  auto options = std::make_shared<RecordOptions>();
  Command command;
  CLI::App* app = parent.add_subcommand("record", "Post a finished cycle's JUnit XML results to qpriod");
  app->add_option("--server", options->server, "qpriod URL, e.g. http://qprio.internal:8080")->envname("QPRIO_SERVER");
  app->add_option("--project", options->project, "Project name")->envname("QPRIO_PROJECT");
  app->add_option("--cycle", options->cycle, "This CI run's id (pipeline id, commit sha, ...)")->envname("QPRIO_CYCLE");
  app->add_option("--revision", options->revision,
                  "The commit this cycle tested, e.g. \"$GITHUB_SHA\" or \"$CI_COMMIT_SHA\" (1..256 bytes): reruns of "
                  "one commit that disagree mark a test flaky")
      ->envname("QPRIO_REVISION")
      ->check([](const std::string& text) -> std::string {
        if (text.size() > 256) return "--revision must be at most 256 bytes";
        return {};
      });
  app->add_option("--token", options->token, "API token")->envname("QPRIO_TOKEN");
  std::vector<std::string> id_formats = {"auto"};
  for (const auto& [name, format] : id_format_names()) id_formats.push_back(name);
  app->add_option("--id-format", options->id_format,
                  "Test ids: auto (pytest node ids for pytest's reports, canonical otherwise), canonical, pytest, gtest "
                  "or ctest")
      ->capture_default_str()
      ->check(CLI::IsMember(id_formats));
  app->add_option("--timeout", options->timeout, "Seconds to wait for the server")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  add_change_options(*app, options->changes);
  app->add_flag("--strict", options->strict,
                "Fail (exit 1) instead of warning when anything goes wrong (except --changed-files and "
                "--changed-since problems: the change list is an optimisation)");
  app->add_flag("--no-executed-order", options->no_executed_order,
                "Do not send the reports' testcase order as the order the tests ran (for reports written in "
                "another order than the run's)");
  app->add_option("REPORT", options->reports, "JUnit XML files, directories or globs")->required();
  command.app = app;
  command.run = [options] { return run_record(*options); };
  return command;
}

}  // namespace qprio::client
