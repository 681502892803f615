// parse_config: defaults, every flag and env var, --listen parsing, the non-loopback token rule, --token-file, repeated flags, exit 2 naming the bad flag.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "server/runtime/config.h"
#include "tests/support/temp_dir.h"

namespace qprio::server {
namespace {

class ConfigTest : public ::testing::Test {
 protected:
  static constexpr const char* kEnv[] = {"QPRIO_LISTEN",        "QPRIO_DB",
                                         "QPRIO_TOKEN",         "QPRIO_RETAIN_CYCLES",
                                         "QPRIO_LARGE_REQUEST_THREADS", "QPRIO_HEAP_RETAIN_MIB"};

  void SetUp() override {
    for (const char* name : kEnv) {
      const char* value = std::getenv(name);
      saved_.push_back(value ? std::optional<std::string>(value) : std::nullopt);
      ::unsetenv(name);
    }
  }
  void TearDown() override {
    for (std::size_t i = 0; i < saved_.size(); ++i) {
      if (saved_[i]) {
        ::setenv(kEnv[i], saved_[i]->c_str(), 1);
      } else {
        ::unsetenv(kEnv[i]);
      }
    }
  }

  static ConfigOutcome parse(std::vector<std::string> args) {
    args.insert(args.begin(), "qpriod");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    return parse_config(static_cast<int>(args.size()), argv.data());
  }

  // Expects a run with a config; returns it (defaults when refused, after a failure).
  static Config ok(std::vector<std::string> args) {
    const ConfigOutcome outcome = parse(std::move(args));
    EXPECT_EQ(outcome.exit_code, 0) << outcome.message;
    EXPECT_TRUE(outcome.config.has_value()) << outcome.message;
    return outcome.config.value_or(Config{});
  }

  // Expects exit 2 with a message naming `needle`.
  static void refused(std::vector<std::string> args, const std::string& needle) {
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    const ConfigOutcome outcome = parse(std::move(args));
    EXPECT_EQ(outcome.exit_code, 2) << joined << "-> " << outcome.message;
    EXPECT_FALSE(outcome.config.has_value()) << joined;
    EXPECT_NE(outcome.message.find(needle), std::string::npos) << joined << "-> " << outcome.message;
    EXPECT_EQ(outcome.message.rfind("qpriod: ", 0), 0u) << outcome.message;
  }

  std::string write_file(const std::string& name, const std::string& content) {
    const auto path = dir_.file(name);
    std::ofstream(path, std::ios::binary) << content;
    return path.string();
  }

 private:
  std::vector<std::optional<std::string>> saved_;
  qprio::testing::TempDir dir_;
};

TEST_F(ConfigTest, DefaultsWithNoArguments) {
  const ConfigOutcome outcome = parse({});
  EXPECT_EQ(outcome.exit_code, 0);
  EXPECT_EQ(outcome.message, "");
  ASSERT_TRUE(outcome.config.has_value());
  const Config& c = *outcome.config;
  EXPECT_EQ(c.host, "127.0.0.1");
  EXPECT_EQ(c.port, 8080);
  EXPECT_EQ(c.db_path, "./qprio.db");
  EXPECT_EQ(c.threads, 16);
  EXPECT_EQ(c.max_body_bytes, 32u * 1024u * 1024u);
  EXPECT_EQ(c.log_level, "info");
  EXPECT_EQ(c.log_format, "text");
  EXPECT_FALSE(c.token.has_value());
  EXPECT_FALSE(c.allow_unauthenticated);
  EXPECT_EQ(c.port_file, "");
  EXPECT_EQ(c.read_timeout_seconds, 10);
  EXPECT_EQ(c.write_timeout_seconds, 10);
}

TEST_F(ConfigTest, EveryFlagSetsItsField) {
  const Config c = ok({"--listen", "127.0.0.2:0", "--db", "/tmp/x.db", "--threads", "3", "--max-body-bytes", "1024",
                       "--log-level", "debug", "--log-format", "json", "--port-file", "/tmp/port",
                       "--read-timeout", "5", "--write-timeout", "7", "--allow-unauthenticated"});
  EXPECT_EQ(c.host, "127.0.0.2");
  EXPECT_EQ(c.port, 0);
  EXPECT_EQ(c.db_path, "/tmp/x.db");
  EXPECT_EQ(c.threads, 3);
  EXPECT_EQ(c.max_body_bytes, 1024u);
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.log_format, "json");
  EXPECT_EQ(c.port_file, "/tmp/port");
  EXPECT_EQ(c.read_timeout_seconds, 5);
  EXPECT_EQ(c.write_timeout_seconds, 7);
  EXPECT_TRUE(c.allow_unauthenticated);
}

TEST_F(ConfigTest, EqualsSyntaxIsAccepted) {
  const Config c = ok({"--listen=localhost:9001", "--threads=2"});
  EXPECT_EQ(c.host, "localhost");
  EXPECT_EQ(c.port, 9001);
  EXPECT_EQ(c.threads, 2);
}

TEST_F(ConfigTest, EveryLogLevelAndFormatIsAccepted) {
  for (const char* level : {"trace", "debug", "info", "warn", "error", "critical", "off"}) {
    EXPECT_EQ(ok({"--log-level", level}).log_level, level);
  }
  EXPECT_EQ(ok({"--log-format", "text"}).log_format, "text");
}

TEST_F(ConfigTest, RangeLimitsAreInclusive) {
  EXPECT_EQ(ok({"--threads", "1"}).threads, 1);
  EXPECT_EQ(ok({"--threads", "1024"}).threads, 1024);
  EXPECT_EQ(ok({"--max-body-bytes", "1"}).max_body_bytes, 1u);
  EXPECT_EQ(ok({"--max-body-bytes", "4294967296"}).max_body_bytes, std::size_t{1} << 32);
  EXPECT_EQ(ok({"--read-timeout", "3600"}).read_timeout_seconds, 3600);
  EXPECT_EQ(ok({"--write-timeout", "1"}).write_timeout_seconds, 1);
}

TEST_F(ConfigTest, ListenParsesIpv6AndHostnames) {
  const Config v6 = ok({"--listen", "[::1]:0"});
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 0);
  const Config max = ok({"--listen", "127.0.0.1:65535"});
  EXPECT_EQ(max.port, 65535);
}

TEST_F(ConfigTest, MalformedListenExits2NamingTheFlag) {
  for (const char* bad : {"nohost", ":8080", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:80x",
                          "127.0.0.1: 80", "[::1]8080", "[::1]:", "[::1", "[]:80", ""}) {
    SCOPED_TRACE(bad);
    refused({"--listen", bad}, "--listen must be HOST:PORT with a port in 0..65535, got '" + std::string(bad) + "'");
  }
}

TEST_F(ConfigTest, NonLoopbackWithoutATokenIsRefused) {
  for (const char* address : {"0.0.0.0:8080", "10.1.2.3:80", "[::]:80", "example.com:80", "127.0.0.1.evil.com:80"}) {
    SCOPED_TRACE(address);
    refused({"--listen", address}, "refusing to listen on");
  }
}

TEST_F(ConfigTest, NonLoopbackIsAllowedWithATokenOrExplicitly) {
  ::setenv("QPRIO_TOKEN", "env-secret", 1);
  const Config with_env = ok({"--listen", "0.0.0.0:8080"});
  ASSERT_TRUE(with_env.token.has_value());
  EXPECT_EQ(*with_env.token, "env-secret");
  ::unsetenv("QPRIO_TOKEN");

  const Config with_file = ok({"--listen", "0.0.0.0:8080", "--token-file", write_file("token", "file-secret\n")});
  EXPECT_EQ(with_file.token, "file-secret");

  const Config allowed = ok({"--listen", "0.0.0.0:8080", "--allow-unauthenticated"});
  EXPECT_FALSE(allowed.token.has_value());
  EXPECT_TRUE(allowed.allow_unauthenticated);
}

TEST_F(ConfigTest, TokenFileIsTrimmedAtTheEndOnly) {
  EXPECT_EQ(ok({"--token-file", write_file("t1", "abc\r\n")}).token, "abc");
  EXPECT_EQ(ok({"--token-file", write_file("t2", "abc \t\n\n")}).token, "abc");
  EXPECT_EQ(ok({"--token-file", write_file("t3", "  abc")}).token, "  abc");
  EXPECT_EQ(ok({"--token-file", write_file("t4", "a b")}).token, "a b");
}

TEST_F(ConfigTest, TokenFileWinsOverTheEnvironment) {
  ::setenv("QPRIO_TOKEN", "env-secret", 1);
  EXPECT_EQ(ok({"--token-file", write_file("token", "file-secret")}).token, "file-secret");
}

TEST_F(ConfigTest, AnEmptyTokenEnvironmentVariableIsNoToken) {
  ::setenv("QPRIO_TOKEN", "", 1);
  EXPECT_FALSE(ok({}).token.has_value());
  refused({"--listen", "0.0.0.0:1"}, "without an API token");
}

TEST_F(ConfigTest, UnreadableOrEmptyTokenFileExits2) {
  refused({"--token-file", "/nonexistent/dir/token"}, "cannot read --token-file /nonexistent/dir/token");
  const std::string empty = write_file("empty", "");
  refused({"--token-file", empty}, "--token-file " + empty + " is empty");
  const std::string blank = write_file("blank", " \n\r\n");
  refused({"--token-file", blank}, "is empty");
}

TEST_F(ConfigTest, EnvironmentSetsListenAndDatabase) {
  ::setenv("QPRIO_LISTEN", "127.0.0.5:7000", 1);
  ::setenv("QPRIO_DB", "/var/lib/qprio/q.db", 1);
  const Config c = ok({});
  EXPECT_EQ(c.host, "127.0.0.5");
  EXPECT_EQ(c.port, 7000);
  EXPECT_EQ(c.db_path, "/var/lib/qprio/q.db");
}

TEST_F(ConfigTest, FlagsWinOverTheEnvironment) {
  ::setenv("QPRIO_LISTEN", "127.0.0.5:7000", 1);
  ::setenv("QPRIO_DB", "/env.db", 1);
  const Config c = ok({"--listen", "127.0.0.1:7001", "--db", "/flag.db"});
  EXPECT_EQ(c.port, 7001);
  EXPECT_EQ(c.db_path, "/flag.db");
}

TEST_F(ConfigTest, AMalformedListenFromTheEnvironmentExits2) {
  ::setenv("QPRIO_LISTEN", "garbage", 1);
  refused({}, "--listen must be HOST:PORT");
  ::setenv("QPRIO_LISTEN", "0.0.0.0:80", 1);
  refused({}, "refusing to listen on 0.0.0.0");
}

TEST_F(ConfigTest, RepeatedFlagsTakeTheLastValue) {
  const Config c = ok({"--listen", "0.0.0.0:1", "--listen", "127.0.0.1:2", "--threads", "2", "--threads", "5",
                       "--db", "a.db", "--db", "b.db", "--log-level", "error", "--log-level", "warn",
                       "--max-body-bytes", "10", "--max-body-bytes", "20"});
  EXPECT_EQ(c.host, "127.0.0.1");  // the refused non-loopback address was overridden
  EXPECT_EQ(c.port, 2);
  EXPECT_EQ(c.threads, 5);
  EXPECT_EQ(c.db_path, "b.db");
  EXPECT_EQ(c.log_level, "warn");
  EXPECT_EQ(c.max_body_bytes, 20u);
}

TEST_F(ConfigTest, RepeatedTokenFilesTakeTheLast) {
  const std::string first = write_file("first", "one");
  const std::string second = write_file("second", "two");
  EXPECT_EQ(ok({"--token-file", first, "--token-file", second}).token, "two");
}

TEST_F(ConfigTest, BadValuesExit2NamingTheFlag) {
  refused({"--threads", "0"}, "--threads");
  refused({"--threads", "1025"}, "--threads");
  refused({"--threads", "many"}, "--threads");
  refused({"--max-body-bytes", "0"}, "--max-body-bytes");
  refused({"--max-body-bytes", "4294967297"}, "--max-body-bytes");
  refused({"--max-body-bytes", "-1"}, "--max-body-bytes");
  refused({"--log-level", "verbose"}, "--log-level");
  refused({"--log-level", "INFO"}, "--log-level");
  refused({"--log-format", "xml"}, "--log-format");
  refused({"--read-timeout", "0"}, "--read-timeout");
  refused({"--read-timeout", "3601"}, "--read-timeout");
  refused({"--write-timeout", "0"}, "--write-timeout");
  refused({"--write-timeout", "1.5"}, "--write-timeout");
}

TEST_F(ConfigTest, AMissingValueOrAnUnknownFlagExits2) {
  refused({"--threads"}, "--threads");
  refused({"--no-such-flag"}, "--no-such-flag");
  refused({"stray"}, "stray");
}

TEST_F(ConfigTest, ListenOnAnUnbracketedIpv6AddressIsAFormatError) {
  refused({"--listen", "::1"}, "--listen must be HOST:PORT");
}

TEST_F(ConfigTest, HelpAndVersionExit0WithAMessage) {
  const ConfigOutcome help = parse({"--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_FALSE(help.config.has_value());
  for (const char* flag : {"--listen", "--db", "--threads", "--max-body-bytes", "--log-level", "--log-format",
                           "--token-file", "--allow-unauthenticated", "--port-file", "--read-timeout",
                           "--write-timeout", "--large-request-threads", "--heap-retain-mib", "--version"}) {
    EXPECT_NE(help.message.find(flag), std::string::npos) << flag;
  }
  const ConfigOutcome version = parse({"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_FALSE(version.config.has_value());
  EXPECT_EQ(version.message.rfind("qpriod ", 0), 0u) << version.message;
  EXPECT_EQ(version.message.back(), '\n');
}

TEST_F(ConfigTest, RetainCyclesDefaultsTo2000AndZeroKeepsEverything) {
  EXPECT_EQ(ok({}).retain_cycles, 2000u);
  EXPECT_EQ(ok({"--retain-cycles", "0"}).retain_cycles, 0u);
  EXPECT_EQ(ok({"--retain-cycles", "1"}).retain_cycles, 1u);
  ::setenv("QPRIO_RETAIN_CYCLES", "77", 1);
  EXPECT_EQ(ok({}).retain_cycles, 77u);
  EXPECT_EQ(ok({"--retain-cycles", "5"}).retain_cycles, 5u);  // the flag wins
  ::unsetenv("QPRIO_RETAIN_CYCLES");
  refused({"--retain-cycles", "-1"}, "--retain-cycles");
  refused({"--retain-cycles", "many"}, "--retain-cycles");
}

TEST_F(ConfigTest, FullEveryDefaultsToOffAndOutOfRangeIsRefused) {
  EXPECT_EQ(ok({}).full_every, 0u);
  EXPECT_EQ(ok({"--full-every", "5"}).full_every, 5u);
  EXPECT_EQ(ok({"--full-every", "100000"}).full_every, 100000u);
  refused({"--full-every", "100001"}, "--full-every");
  refused({"--full-every", "-1"}, "--full-every");
  refused({"--full-every", "often"}, "--full-every");
}

TEST_F(ConfigTest, LargeRequestThreadsDefaultToOneAndComeFromFlagOrEnvironment) {
  EXPECT_EQ(ok({}).large_request_threads, 1);
  EXPECT_EQ(ok({"--large-request-threads", "4"}).large_request_threads, 4);
  EXPECT_EQ(ok({"--large-request-threads", "64"}).large_request_threads, 64);
  ::setenv("QPRIO_LARGE_REQUEST_THREADS", "3", 1);
  EXPECT_EQ(ok({}).large_request_threads, 3);
  EXPECT_EQ(ok({"--large-request-threads", "2"}).large_request_threads, 2);  // the flag wins
  ::unsetenv("QPRIO_LARGE_REQUEST_THREADS");
  refused({"--large-request-threads", "0"}, "--large-request-threads");
  refused({"--large-request-threads", "65"}, "--large-request-threads");
  refused({"--large-request-threads", "two"}, "--large-request-threads");
}

TEST_F(ConfigTest, HeapRetainDefaultsTo256MibAndZeroKeepsNothing) {
  EXPECT_EQ(ok({}).heap_retain_mib, 256u);
  EXPECT_EQ(ok({"--heap-retain-mib", "0"}).heap_retain_mib, 0u);
  EXPECT_EQ(ok({"--heap-retain-mib", "2047"}).heap_retain_mib, 2047u);
  ::setenv("QPRIO_HEAP_RETAIN_MIB", "64", 1);
  EXPECT_EQ(ok({}).heap_retain_mib, 64u);
  EXPECT_EQ(ok({"--heap-retain-mib", "32"}).heap_retain_mib, 32u);  // the flag wins
  ::unsetenv("QPRIO_HEAP_RETAIN_MIB");
  refused({"--heap-retain-mib", "2048"}, "--heap-retain-mib");
  refused({"--heap-retain-mib", "-1"}, "--heap-retain-mib");
}

TEST_F(ConfigTest, HelpNamesTheBackupSubcommand) {
  const ConfigOutcome outcome = parse({"--help"});
  EXPECT_NE(outcome.message.find("qpriod backup --db PATH --to FILE"), std::string::npos) << outcome.message;
  EXPECT_NE(outcome.message.find("--retain-cycles"), std::string::npos) << outcome.message;
}

TEST(IsLoopbackHost, AcceptsOnlyAddressesOfThisMachine) {
  EXPECT_TRUE(is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(is_loopback_host("127.255.255.254"));
  EXPECT_TRUE(is_loopback_host("localhost"));
  EXPECT_TRUE(is_loopback_host("::1"));
  EXPECT_FALSE(is_loopback_host("0.0.0.0"));
  EXPECT_FALSE(is_loopback_host("::"));
  EXPECT_FALSE(is_loopback_host("128.0.0.1"));
  EXPECT_FALSE(is_loopback_host("10.0.0.1"));
  EXPECT_FALSE(is_loopback_host("127.0.0.1.example.com"));
  EXPECT_FALSE(is_loopback_host("127.example.com"));
  EXPECT_FALSE(is_loopback_host("127.0.0"));
  EXPECT_FALSE(is_loopback_host("localhost.example.com"));
  EXPECT_FALSE(is_loopback_host(""));
}

TEST(SplitListenAddress, SplitsHostAndPort) {
  EXPECT_EQ(split_listen_address("127.0.0.1:8080"), std::make_pair(std::string("127.0.0.1"), 8080));
  EXPECT_EQ(split_listen_address("[::1]:0"), std::make_pair(std::string("::1"), 0));
  EXPECT_EQ(split_listen_address("[fe80::1%eth0]:443"), std::make_pair(std::string("fe80::1%eth0"), 443));
  EXPECT_EQ(split_listen_address("host:65535"), std::make_pair(std::string("host"), 65535));
}

// A host holding ':' must be bracketed ("[v6]:PORT"): unbracketed, "::1" would split into host ":" and port 1.
TEST(SplitListenAddress, AnUnbracketedIpv6AddressIsMalformed) {
  EXPECT_FALSE(split_listen_address("::1").has_value());
  EXPECT_FALSE(split_listen_address("fe80::1").has_value());
  EXPECT_FALSE(split_listen_address("::1:8080").has_value());
}

TEST(SplitListenAddress, RefusesMalformedAddresses) {
  for (const char* bad : {"", "host", "host:", ":80", "host:65536", "host:-1", "host:+1", "host:1.5", "[::1]",
                          "[::1]80", "[::1]:", "[]:80", "[::1:80"}) {
    EXPECT_FALSE(split_listen_address(bad).has_value()) << bad;
  }
}

}  // namespace
}  // namespace qprio::server
