// The fuzz targets' oracle beyond the sanitizers: FUZZ_CHECK aborts (a libFuzzer crash, saved as a
// crash-* input) when a parser breaks its own contract, e.g. accepts a value it documents as refused or
// throws something other than its typed error. Header-only; each target is single-threaded.
#pragma once

#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(cond)                                                                \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "fuzz check failed at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)
