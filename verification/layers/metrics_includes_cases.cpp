// Must not compile: core/metrics knows no case type (verification/CMakeLists.txt, the layering
// checks). The first include is the layer's own and must be found.
#include "core/metrics/particle_set.hpp"
#include "core/cases/case_file.hpp"
