// Internal hooks of lod.cpp for tests; not part of the API.
#pragma once

#include "wavelod/wavelod.h"

namespace wavelod::detail
{
// With `on`, every following selectByView on this Lod decides every vertex again, as after a
// reset: the result the incremental update must equal.
void setDecideEverything(Lod* lod, bool on);
} // namespace wavelod::detail
