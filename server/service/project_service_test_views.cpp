// ProjectService's per-test views. The list is summarised from the project's committed model (the
// histories it ranks with, in memory and checked against the stored version as prioritize's are),
// sorted and cut to the limit, and only then the cycles it names looked up (one query for the distinct
// cycles). One test's detail reads its stored row and newest results.
#include "server/service/project_service.h"
#include "server/service/service_error.h"
#include "server/store/store.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

void name_cycles_from(store::Store& store, const std::string& project, std::span<TestSummary> tests) {
  const std::vector<std::uint64_t> seqs = cycles_to_name(tests);
  if (seqs.empty()) return;
  const auto ids = store.cycle_ids(project, seqs);
  name_cycles(tests, seqs, ids);
}

}  // namespace

TestList ProjectService::tests(const std::string& project, const TestsQuery& query) {
  require_project_name(project);
  const ProjectModelPtr model = committed_model(project);
  if (!model) throw project_not_found(project);
  TestList list = test_list_of(model->prioritizer, query);
  name_cycles_from(store_, project, list.tests);
  return list;
}

TestDetail ProjectService::test(const std::string& project, const std::string& test) {
  require_project_name(project);
  if (!valid_test_name(test)) {
    throw invalid_field("test", "test must be 1 to " + std::to_string(kMaxTestNameBytes) + " bytes of valid UTF-8");
  }
  auto found = store_.test_results(project, test, kTestResultsShown);
  if (!found) {
    if (!store_.project_exists(project)) throw project_not_found(project);
    throw ServiceError(ServiceErrorKind::test_not_found, "test", "project '" + project + "' has no test '" + test + "'");
  }
  TestDetail detail;
  detail.summary = summarize_test(found->test);
  name_cycles_from(store_, project, std::span<TestSummary>(&detail.summary, 1));
  detail.results = std::move(found->results);
  return detail;
}

std::vector<FlakyTest> ProjectService::flaky(const std::string& project, std::size_t window) {
  require_project_name(project);
  auto rows = store_.flaky_tests(project, window);
  if (!rows) throw project_not_found(project);
  return flaky_tests_of(std::move(*rows));
}

}  // namespace qprio::server
