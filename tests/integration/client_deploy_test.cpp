// The deployment files, checked offline (no Docker engine here): the Dockerfile against the built
// binaries (deploy/check-image.sh), the image's health check against a real qpriod, the image's
// environment against qpriod's own start-up rules, the systemd unit with systemd-analyze, and the
// compose file and CI examples for the pieces the issue requires.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/daemon.h"
#include "tests/support/paths.h"
#include "tests/support/text.h"

namespace {

namespace fs = std::filesystem;

const fs::path kSource = QPRIO_SOURCE_DIR;

using qprio::testing::read_text_file;

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct Shell {
  int exit_code = -1;
  std::string output;
};

Shell sh(const std::string& command) {
  Shell result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) result.output.append(buffer, n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

bool have(const std::string& tool) { return sh("command -v " + tool + " >/dev/null").exit_code == 0; }

TEST(Dockerfile, MatchesTheBuiltBinariesAndCi) {
  if (!have("dpkg") || !have("ldd")) GTEST_SKIP() << "needs dpkg and ldd (Debian)";
  const fs::path bin = qprio::testing::qpriod_binary().parent_path();
  const Shell check = sh("bash " + shell_quote((kSource / "deploy/check-image.sh").string()) + " " +
                         shell_quote(bin.string()));
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("check-image: ok"), std::string::npos) << check.output;
}

// check-image.sh run on a copy of the files it reads, with one of them replaced: `file` gets `text`.
Shell check_image_with(const std::string& file, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("qprio-check-image-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "deploy");
  fs::create_directories(dir / ".ci");
  for (const char* f : {"Dockerfile", ".ci/run", "deploy/check-image.sh", "deploy/install-deps.sh",
                        "deploy/healthcheck.sh", "deploy/runtime-packages.txt"})
    fs::copy_file(kSource / f, dir / f);
  std::ofstream(dir / file, std::ios::trunc) << text;
  const fs::path bin = qprio::testing::qpriod_binary().parent_path();
  const Shell check = sh("bash " + shell_quote((dir / "deploy/check-image.sh").string()) + " " +
                         shell_quote(bin.string()));
  fs::remove_all(dir);
  return check;
}

TEST(Dockerfile, CheckImageNoticesAMissingRuntimePackage) {
  if (!have("dpkg") || !have("ldd")) GTEST_SKIP() << "needs dpkg and ldd (Debian)";
  // A copy of the deploy files with one package dropped must fail the check.
  const Shell check =
      check_image_with("deploy/runtime-packages.txt", "libcpp-httplib0.11\nlibfmt9\nlibspdlog1.10\nlibsqlite3-0\n");
  EXPECT_NE(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("libpugixml1v5"), std::string::npos) << check.output;
}

TEST(Dockerfile, CheckImageNoticesABuildUnlikeCi) {
  if (!have("dpkg") || !have("ldd")) GTEST_SKIP() << "needs dpkg and ldd (Debian)";
  // The build stage may only narrow CI's command to the shipped binaries; other options must fail.
  std::string dockerfile = read_text_file(kSource / "Dockerfile");
  const std::string ci_build = "RUN cmake -S . -B build && cmake --build build -j2 --target qpriod qprio\n";
  ASSERT_NE(dockerfile.find(ci_build), std::string::npos);
  dockerfile.replace(dockerfile.find(ci_build), ci_build.size(),
                     "RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Debug && cmake --build build -j2 --target qpriod qprio\n");
  const Shell check = check_image_with("Dockerfile", dockerfile);
  EXPECT_NE(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("is not what .ci/run runs"), std::string::npos) << check.output;
}

// ENV lines of the runtime stage: KEY=VALUE pairs, continuation lines joined.
std::map<std::string, std::string> dockerfile_env() {
  std::string text = std::regex_replace(read_text_file(kSource / "Dockerfile"), std::regex("\\\\\n\\s*"), " ");
  std::map<std::string, std::string> env;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (!line.starts_with("ENV ")) continue;
    std::istringstream words(line.substr(4));
    for (std::string word; words >> word;) {
      const std::size_t eq = word.find('=');
      if (eq != std::string::npos) env[word.substr(0, eq)] = word.substr(eq + 1);
    }
  }
  return env;
}

TEST(Dockerfile, ImageEnvironmentListensEverywhereAndNeedsTheToken) {
  const auto env = dockerfile_env();
  ASSERT_EQ(env.count("QPRIO_LISTEN"), 1u);
  EXPECT_EQ(env.at("QPRIO_LISTEN"), "0.0.0.0:8080");
  EXPECT_EQ(env.at("QPRIO_DB"), "/var/lib/qprio/qprio.db");
  // The image's own settings (database moved to a temp dir): qpriod must refuse without a token.
  const fs::path dir = fs::temp_directory_path() / ("qprio-image-env-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto refused = qprio::testing::run_qpriod(
      {}, {{"QPRIO_LISTEN", env.at("QPRIO_LISTEN")}, {"QPRIO_DB", (dir / "qprio.db").string()}});
  fs::remove_all(dir);
  EXPECT_NE(refused.exit_code, 0) << refused.output;
  EXPECT_NE(refused.output.find("QPRIO_TOKEN"), std::string::npos) << refused.output;
}

TEST(Healthcheck, PassesAgainstARunningDaemonAndFailsWithoutOne) {
  const std::string script = shell_quote((kSource / "deploy/healthcheck.sh").string());
  int port = 0;
  {
    qprio::testing::Daemon daemon;
    port = daemon.port();
    const Shell ok = sh("QPRIO_LISTEN=0.0.0.0:" + std::to_string(port) + " bash " + script);
    EXPECT_EQ(ok.exit_code, 0) << ok.output;
    EXPECT_EQ(sh("bash " + script + " " + std::to_string(port)).exit_code, 0);
  }
  const Shell down = sh("QPRIO_LISTEN=0.0.0.0:" + std::to_string(port) + " bash " + script);
  EXPECT_NE(down.exit_code, 0) << down.output;
}

TEST(SystemdUnit, HasTheRequiredHardening) {
  const std::string unit = read_text_file(kSource / "deploy/qpriod.service");
  for (const char* line : {"DynamicUser=yes", "StateDirectory=qprio", "ProtectSystem=strict", "NoNewPrivileges=yes",
                           "Restart=on-failure", "EnvironmentFile=/etc/qprio/qpriod.env",
                           "Environment=QPRIO_DB=/var/lib/qprio/qprio.db"}) {
    EXPECT_NE(unit.find(std::string("\n") + line + "\n"), std::string::npos) << line;
  }
}

TEST(SystemdUnit, VerifiesCleanlyAndScoresAsHardened) {
  if (!have("systemd-analyze")) GTEST_SKIP() << "systemd-analyze not installed";
  const fs::path dir = fs::temp_directory_path() / ("qprio-unit-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Point the unit at the built binary and a real env file so verify checks everything else.
  std::string unit = read_text_file(kSource / "deploy/qpriod.service");
  unit = std::regex_replace(unit, std::regex("/usr/local/bin/qpriod"), qprio::testing::qpriod_binary().string());
  unit = std::regex_replace(unit, std::regex("/etc/qprio/qpriod.env"), (dir / "qpriod.env").string());
  std::ofstream(dir / "qpriod.service") << unit;
  std::ofstream(dir / "qpriod.env") << "QPRIO_TOKEN=test\n";
  const std::string path = shell_quote((dir / "qpriod.service").string());
  const Shell verify = sh("timeout 60 systemd-analyze verify " + path);
  const Shell security = sh("timeout 60 systemd-analyze security --offline=yes " + path);
  fs::remove_all(dir);
  EXPECT_EQ(verify.exit_code, 0) << verify.output;
  EXPECT_EQ(verify.output.find(".service:"), std::string::npos) << "systemd complained:\n" << verify.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(security.output, m, std::regex("Overall exposure level for [^:]+: ([0-9.]+)")))
      << security.output;
  EXPECT_LE(std::stod(m[1].str()), 2.0) << security.output;  // systemd rates <= 2 as "OK"
}

TEST(Compose, NamedVolumeAndTokenFromTheEnvironment) {
  const std::string compose = read_text_file(kSource / "deploy/docker-compose.yml");
  EXPECT_NE(compose.find("- qprio-data:/var/lib/qprio"), std::string::npos);
  EXPECT_NE(compose.find("\nvolumes:\n  qprio-data:"), std::string::npos);
  EXPECT_NE(compose.find("QPRIO_TOKEN: ${QPRIO_TOKEN:?"), std::string::npos);
  EXPECT_NE(compose.find("dockerfile: Dockerfile"), std::string::npos);
}

TEST(CiExamples, PrioritizeBeforeAndRecordAlwaysAfter) {
  const std::map<std::string, std::string> always = {{"github-actions-ctest.yml", "if: always()"},
                                                     {"gitlab-ci-ctest.yml", "after_script:"}};
  for (const auto& [file, marker] : always) {
    const std::string text = read_text_file(kSource / "deploy/ci" / file);
    ASSERT_FALSE(text.empty()) << file;
    const std::size_t prioritize = text.find("qprio prioritize");
    const std::size_t run = text.find("ctest --test-dir build -j2");
    const std::size_t record = text.find("qprio record");
    ASSERT_NE(prioritize, std::string::npos) << file;
    ASSERT_NE(run, std::string::npos) << file;
    ASSERT_NE(record, std::string::npos) << file;
    EXPECT_LT(prioritize, run) << file;
    EXPECT_LT(run, record) << file;
    const std::size_t guard = text.find(marker);
    EXPECT_TRUE(guard != std::string::npos && guard < record) << file << ": record must run even when tests fail";
    // The cost file is merged by qprio, never overwritten by a shell line.
    EXPECT_EQ(text.find("awk"), std::string::npos) << file;
    EXPECT_NE(text.find("--ctest-cost-file"), std::string::npos) << file;
  }
  // pytest: the plugin orders and records in the same pytest run; no unquoted $(cat ...) word lists.
  for (const char* file : {"github-actions-pytest.yml", "gitlab-ci-pytest.yml"}) {
    const std::string text = read_text_file(kSource / "deploy/ci" / file);
    ASSERT_FALSE(text.empty()) << file;
    EXPECT_NE(text.find("-p qprio_pytest"), std::string::npos) << file;
    EXPECT_EQ(text.find("$(cat"), std::string::npos) << file;
    EXPECT_EQ(text.find("grep '::'"), std::string::npos) << file;
  }
}

// cmake --install puts both binaries and the runner integrations under the prefix.
TEST(CmakeInstall, InstallsQpriodBesideQprioAndThePlugins) {
  const fs::path build = qprio::testing::qpriod_binary().parent_path().parent_path();
  const fs::path prefix = fs::temp_directory_path() / ("qprio-install-" + std::to_string(::getpid()));
  fs::remove_all(prefix);
  const Shell install = sh("cmake --install " + shell_quote(build.string()) + " --prefix " + shell_quote(prefix.string()));
  EXPECT_EQ(install.exit_code, 0) << install.output;
  for (const char* file : {"bin/qpriod", "bin/qprio", "share/qprio/pytest/qprio_pytest/__init__.py",
                           "share/qprio/jest/qprio-sequencer.js", "share/qprio/jest/qprio-reporter.js",
                           "share/qprio/jest/qprio-common.js"})
    EXPECT_TRUE(fs::exists(prefix / file)) << file << "\n" << install.output;
  EXPECT_EQ(::access((prefix / "bin/qpriod").c_str(), X_OK), 0);
  // The plugin is a package: pytest loads it from the prefix the documented way only when every one of
  // its modules was installed.
  const std::string plugin_dir = (prefix / "share/qprio/pytest").string();
  const Shell plugin = sh("PYTHONDONTWRITEBYTECODE=1 PYTHONPATH=" + shell_quote(plugin_dir) +
                          " /usr/bin/python3 -m pytest -p qprio_pytest --help");
  EXPECT_EQ(plugin.exit_code, 0) << plugin.output;
  EXPECT_NE(plugin.output.find("--qprio-server"), std::string::npos) << plugin.output;
  EXPECT_FALSE(fs::exists(prefix / "share/qprio/pytest/qprio_pytest/__pycache__"));
  fs::remove_all(prefix);
}

// A retried job must post under a new cycle id (the same id with other durations is a 409): every
// example's id includes the attempt where the CI has one (GitHub's run_attempt; GitLab's CI_JOB_ID is
// new for each retry of a job).
TEST(CiExamples, CycleIdsArePerAttempt) {
  for (const char* file : {"github-actions-pytest.yml", "github-actions-ctest.yml"}) {
    const std::string text = read_text_file(kSource / "deploy/ci" / file);
    EXPECT_NE(text.find("QPRIO_CYCLE: ${{ github.run_id }}.${{ github.run_attempt }}"), std::string::npos) << file;
  }
  for (const char* file : {"gitlab-ci-pytest.yml", "gitlab-ci-ctest.yml"}) {
    const std::string text = read_text_file(kSource / "deploy/ci" / file);
    EXPECT_NE(text.find("QPRIO_CYCLE: $CI_JOB_ID"), std::string::npos) << file;
  }
  const std::string readme = read_text_file(kSource / "README.md");
  EXPECT_EQ(readme.find("--cycle \"$GITHUB_RUN_ID\" "), std::string::npos) << "a GitHub run id alone repeats on re-runs";
}

}  // namespace

// .ci/run: the README's test command comes first and unchanged, then every hardening stage, each a
// script that exists and is executable; every fuzz target has a seed corpus.
TEST(CiRun, RunsTheReadmeCommandFirstThenEveryHardeningStage) {
  const std::string run = read_text_file(kSource / ".ci/run");
  const std::string readme = read_text_file(kSource / "README.md");
  const std::string command =
      "./deploy/install-deps.sh && cmake -S . -B build && cmake --build build -j2 && ctest --test-dir build --output-on-failure -j2";
  ASSERT_NE(readme.find(command), std::string::npos) << "README's test command changed";
  const std::size_t first = run.find(command);
  ASSERT_NE(first, std::string::npos) << run;
  std::size_t previous = first;
  for (const char* stage : {".ci/sanitizers.sh address", ".ci/sanitizers.sh thread", ".ci/fuzz.sh", ".ci/image.sh"}) {
    const std::size_t at = run.find(stage);
    ASSERT_NE(at, std::string::npos) << stage;
    EXPECT_GT(at, previous) << stage << " runs out of order";
    previous = at;
    const std::string script = std::string(stage).substr(0, std::string(stage).find(' '));
    EXPECT_EQ(::access((kSource / script).c_str(), X_OK), 0) << script << " is not executable";
  }
  std::size_t targets = 0;
  for (const auto& entry : fs::directory_iterator(kSource / "tests/fuzz")) {
    const std::string name = entry.path().filename().string();
    if (!name.ends_with("_fuzz.cpp")) continue;
    ++targets;
    const fs::path corpus = kSource / "tests/fuzz/corpus" / name.substr(0, name.size() - std::string("_fuzz.cpp").size());
    ASSERT_TRUE(fs::is_directory(corpus)) << corpus;
    EXPECT_FALSE(fs::is_empty(corpus)) << corpus;
  }
  EXPECT_EQ(targets, 12u);  // one per parser of untrusted input, the JSON Lines reader, the change-evidence blob and the model delta included
}
