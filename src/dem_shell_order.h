/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   A rank's dem/shell bonds in evaluation order: the one list that the bond style, its
   history store, its first pass and the Poisson schedule share between neighbour builds.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_ORDER_H
#define DEMSHELL_ORDER_H

#include <vector>

namespace DEMShell {

// A bond: its bondlist row (whose type the passes read: other fixes may turn it off) and
// its atoms, lower atom ID first. Its history row is its position in the order.
struct BondEntry {
  int n, a, b;
};

// The bonds law by law (law m at positions [begin[m], begin[m + 1])), each law's in the
// order of their atom-ID pairs, so that every atom sums its bonds in the same order on
// every rank that owns it (results do not depend on the decomposition, bit for bit).
struct EvaluationOrder {
  std::vector<BondEntry> bonds;
  std::vector<int> begin;
  int size() const { return static_cast<int>(bonds.size()); }
};

}    // namespace DEMShell

#endif
