/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The stable time step of a dem/shell lattice: an upper bound of its highest angular
   frequency from the bonds' springs and the particles' masses and rotary inertias.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_TIMESTEP_H
#define DEMSHELL_TIMESTEP_H

#include "dem_shell_kernel.h"
#include "dem_shell_order.h"

namespace LAMMPS_NS {
class LAMMPS;
}

namespace DEMShell {

/* 2 / omega_max over all ranks, omega_max^2 bounded (Gershgorin) by each particle's row
   sums of the mass-scaled stiffness; the bonds in `order` with their history rows (d0)
   and their types' sections; `poisson`: the coupling raises the normal and bending
   stiffness by up to 1/(1-nu). 0 when no bond has a reference yet. Needs every bond of
   each local atom (newton_bond off). */
double gershgorin_timestep(LAMMPS_NS::LAMMPS *, const EvaluationOrder &order, const double *rows,
                           int nhistory, const Section *sections, bool poisson);

}    // namespace DEMShell

#endif
