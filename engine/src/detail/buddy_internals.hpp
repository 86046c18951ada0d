#pragma once
// Functions of BuDDy's kernel (kernel.c) that libbdd exports but bdd.h does
// not declare. They are only safe between operations, and only here
// (docs/architecture.md, "Raw node indices"):
// - bdd_noderesize grows the node table (Context::reserve_nodes);
// - bdd_makenode finds or creates the node (level, low, high) on raw indices,
//   without a reference: the caller must make sure that no collection can
//   run until its nodes are referenced (enough free nodes: every call takes
//   at most one), and returns 0 when the table is full.
// - bdd_gbc collects garbage now; for the tests that prove a structure keeps
//   its nodes alive;
// - bddrunning, the kernel's "initialised" flag.
extern "C" int bdd_noderesize(int rehash);
extern "C" int bdd_makenode(unsigned int level, int low, int high);
extern "C" void bdd_gbc(void);
// Nonzero while the package runs; cleared after a memory error (context.cpp) so that
// reference counting stops touching tables a failed resize may have freed.
extern "C" int bddrunning;

#include <sense/bdd.hpp>

namespace sense::detail {

// A handle on a raw node (referencing it): the bdd class cannot adopt one.
bdd adopt(int root);

}  // namespace sense::detail
