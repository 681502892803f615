// The JSON calls the daemon tests make to a real qpriod over HTTP: a POST of a JSON body, and the body of
// an answer that must carry a given status. Free functions over the caller's client; one client per thread.
#pragma once

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <string>

namespace qprio::testing {

inline httplib::Result post(httplib::Client& cli, const std::string& path, const nlohmann::json& body) {
  return cli.Post(path, body.dump(), "application/json");
}

// The parsed body of `res`, with a test failure when there is no answer (then null) or its status is not
// `status` (the body is still parsed: the error object says what went wrong).
inline nlohmann::json ok_body(const httplib::Result& res, int status) {
  EXPECT_TRUE(res);
  if (!res) return nlohmann::json();
  EXPECT_EQ(res->status, status) << res->body;
  return nlohmann::json::parse(res->body);
}

}  // namespace qprio::testing
