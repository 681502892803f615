// CapturedLog: while it lives, spdlog's default logger (the one qpriod's log_event writes to) is a logger
// that keeps every message in memory, at every level, so a test can read what the server reported; the
// previous default logger is put back when it is destroyed. Create it before the threads that log start,
// destroy it after they have stopped. The captured lines may be read from any thread.
#pragma once

#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::testing {

class CapturedLog {
 public:
  CapturedLog() : sink_(std::make_shared<Sink>()), previous_(spdlog::default_logger()) {
    auto logger = std::make_shared<spdlog::logger>("captured", sink_);
    logger->set_level(spdlog::level::trace);
    spdlog::set_default_logger(std::move(logger));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  // Every message logged so far (log_event's text: the message, then key=value fields), oldest first.
  std::vector<std::string> lines() const {
    std::lock_guard lock(sink_->lines_mutex);
    return sink_->lines;
  }
  // The first line holding `text`, or empty.
  std::string line_with(std::string_view text) const {
    std::lock_guard lock(sink_->lines_mutex);
    for (const auto& line : sink_->lines)
      if (line.find(text) != std::string::npos) return line;
    return {};
  }
  // Waits until a line holding `text` is logged; false when none came within `bound` (a bound so that a
  // thread that never logs fails the test instead of hanging it, not a timing assertion).
  bool wait_for(std::string_view text, std::chrono::milliseconds bound = std::chrono::seconds(30)) const {
    std::unique_lock lock(sink_->lines_mutex);
    return sink_->logged.wait_for(lock, bound, [&] {
      for (const auto& line : sink_->lines)
        if (line.find(text) != std::string::npos) return true;
      return false;
    });
  }

 private:
  // spdlog calls sink_it_ under base_sink's own mutex; the lines have their own, for the readers.
  struct Sink final : spdlog::sinks::base_sink<std::mutex> {
    mutable std::mutex lines_mutex;
    std::condition_variable logged;
    std::vector<std::string> lines;

   protected:
    void sink_it_(const spdlog::details::log_msg& msg) override {
      {
        std::lock_guard lock(lines_mutex);
        lines.emplace_back(msg.payload.data(), msg.payload.size());
      }
      logged.notify_all();
    }
    void flush_() override {}
  };

  std::shared_ptr<Sink> sink_;
  std::shared_ptr<spdlog::logger> previous_;
};

}  // namespace qprio::testing
