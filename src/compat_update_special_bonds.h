/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   LAMMPS' BPM fix update/special/bonds, whose add_broken_bond() takes a broken pair out
   of the special lists at the next exchange, so that pair styles act between the two
   particles from then on. Installed trees (the PyPI wheel) ship no BPM headers: then the
   one member used here is declared, as LAMMPS defines it.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_COMPAT_UPDATE_SPECIAL_BONDS_H
#define DEMSHELL_COMPAT_UPDATE_SPECIAL_BONDS_H

#if __has_include("fix_update_special_bonds.h")
#include "fix_update_special_bonds.h"
#else
#include "fix.h"

namespace LAMMPS_NS {
class FixUpdateSpecialBonds : public Fix {
 public:
  void add_broken_bond(int, int);
};
}    // namespace LAMMPS_NS
#endif

#endif
