// The main() of every test executable: GoogleTest's, with SIGPIPE ignored first.
// A test that writes into a socket its peer (a daemon answering 413, a server under test) already closed
// must see EPIPE as an error value, not die of the signal and leave its daemon child behind.
#include <gtest/gtest.h>

#include <csignal>

int main(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
