#include "client/ctest_cost.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <unordered_map>

namespace qprio::client {

namespace {

bool has_blank(const std::string& name) { return name.find_first_of(" \t\r\n") != std::string::npos; }

}  // namespace

CostMerge merge_ctest_cost(const std::string& existing, std::span<const std::string> order) {
  CostMerge merge;
  std::unordered_map<std::string, std::size_t> rank;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (has_blank(order[i])) {
      merge.unorderable.push_back(order[i]);
      continue;
    }
    rank.emplace(order[i], i);
  }
  const auto cost_of = [&](std::size_t i) {
    // Far above any measured time, decreasing along the order: ctest sorts by cost, highest first.
    return std::to_string(1000000 + (order.size() - i));
  };
  std::unordered_map<std::string, bool> written;
  std::istringstream in(existing);
  std::string line, out, failed_section;
  bool in_failed = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (in_failed) {
      failed_section += line + "\n";
      continue;
    }
    if (line == "---") {
      in_failed = true;
      continue;
    }
    std::istringstream fields(line);
    std::string name, runs, cost;
    if (!(fields >> name >> runs >> cost)) {
      if (!line.empty()) out += line + "\n";
      continue;
    }
    const auto it = rank.find(name);
    if (it == rank.end() || written.count(name)) {
      out += line + "\n";
      continue;
    }
    out += name + " " + runs + " " + cost_of(it->second) + "\n";
    written[name] = true;
  }
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (has_blank(order[i]) || written.count(order[i])) continue;
    out += order[i] + " 1 " + cost_of(i) + "\n";
    written[order[i]] = true;
  }
  merge.text = out + "---\n" + failed_section;
  return merge;
}

CostMerge write_ctest_cost_file(const std::string& path, std::span<const std::string> order) {
  namespace fs = std::filesystem;
  std::string existing;
  {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      std::ostringstream buffer;
      buffer << in.rdbuf();
      existing = buffer.str();
    }
  }
  CostMerge merge = merge_ctest_cost(existing, order);
  std::error_code ec;
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  const fs::path temporary = target.string() + ".qprio-tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << merge.text;
    if (!out) throw std::runtime_error("--ctest-cost-file: cannot write " + temporary.string());
  }
  fs::rename(temporary, target, ec);
  if (ec) throw std::runtime_error("--ctest-cost-file: cannot replace " + path + ": " + ec.message());
  return merge;
}

}  // namespace qprio::client
