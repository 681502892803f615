// Interim daemon entry point: parses --help/--version until the daemon lands.
#include <CLI/CLI.hpp>

#include <string>

int main(int argc, char** argv) {
  CLI::App app{"qpriod: the qprio daemon"};
  app.set_version_flag("--version", std::string("qpriod ") + QPRIO_VERSION);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
