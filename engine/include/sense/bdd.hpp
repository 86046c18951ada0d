#pragma once
// The one header through which engine users see BuDDy. BuDDy's C++ header
// defines macros (bdd_init, bdd_ithvar, bddtrue, ...): do not name anything of
// ours after them. Plugins and apps use the `bdd` class but never initialise
// BuDDy; the engine's Context does (context.hpp).
#include <bdd.h>
