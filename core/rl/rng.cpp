// Rng is header-only; this unit keeps qprio_core non-empty while the other modules land.
#include "core/rl/rng.h"
