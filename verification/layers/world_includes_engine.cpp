// Must not compile: core/world lies below core/engine (verification/CMakeLists.txt, the layering
// checks). The first include is the layer's own and must be found.
#include "core/world/world.hpp"
#include "core/engine/engine.hpp"
