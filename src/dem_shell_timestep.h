/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The stable time step of a dem/shell lattice: its highest angular frequency by Lanczos
   iteration on the linearised stiffness (dem_shell_stiffness.h), with dot products that
   are the same on any number of ranks, and Gershgorin's bound of it from the bonds'
   springs and the particles' masses and rotary inertias.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_TIMESTEP_H
#define DEMSHELL_TIMESTEP_H

#include "dem_shell_kernel.h"
#include "dem_shell_order.h"

#include <mpi.h>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace DEMShell {

class StiffnessOperator;

/* 2 / omega_max over all ranks, omega_max^2 bounded (Gershgorin) by each particle's row
   sums of the mass-scaled stiffness; the bonds in `order` with their history rows (d0)
   and their types' sections; `poisson`: the coupling raises the normal and bending
   stiffness by up to 1/(1-nu). 0 when no bond has a reference yet. Needs every bond of
   each local atom (newton_bond off). */
double gershgorin_timestep(LAMMPS_NS::LAMMPS *, const EvaluationOrder &order, const double *rows,
                           int nhistory, const Section *sections, bool poisson);

/* the bonds' stiffening over all ranks: the largest over acting bonds of
   max(|r|/d0, d0/|r|)^2 arc^2 (arc = (|theta|/2)/sin(|theta|/2)), by which a bond's
   lever and length (shear lever, crushed fibres' tangent) and its rotation (the rotation
   vector's inverse Jacobian) have raised its stiffness since it was made; 1 at the
   reference. fix dem/shell/timestep estimates again when it has grown. */
double bond_stiffening(LAMMPS_NS::LAMMPS *, const EvaluationOrder &order, const double *rows,
                       int nhistory);

/* sum over all ranks of a[k] b[k] (n local terms), the same bit for bit whatever the
   terms' distribution over the ranks and their order: each term is rounded to a multiple
   of 2^-64 of the largest term (two 64-bit integer parts) and the integers are summed */
double reproducible_dot(MPI_Comm, const double *a, const double *b, long n);

// what the Lanczos iteration found: the largest Ritz value, its residual bound
// beta_k |s_k| (an eigenvalue lies within it), their sum (the estimate), iterations
struct LanczosResult {
  double ritz = 0.0, residual = 0.0, lambda = 0.0;
  int iterations = 0;
  bool converged = false;
};

/* the largest eigenvalue of the operator's mass-scaled stiffness by plain Lanczos (the
   three-term recurrence, in two vectors; no reorthogonalisation: the Ritz values never
   exceed the largest eigenvalue) from a start vector made from the atom IDs, until the largest Ritz value's
   residual bound is below `tolerance` of it or after `max_iterations`; the same on any
   number of ranks (reproducible_dot).
   Warm start: with `warm` (per local atom 6 values, an earlier estimate's top Ritz
   vector, or zero), the start is that vector and the ID-made one, each of unit norm,
   added: every mode keeps about 1/sqrt(2) of the share the ID-made vector alone gives
   it, and the top mode, which moves little between estimates, starts nearly converged.
   An iteration that takes more than LANCZOS_WARM_REFRESH steps leaves its own top Ritz
   vector there (formed by running the recurrence again with its coefficients: as many
   products again, no storage of the Lanczos vectors); a quicker one leaves it as it was. */
constexpr int LANCZOS_WARM_REFRESH = 16;
LanczosResult lanczos_largest(LAMMPS_NS::LAMMPS *, StiffnessOperator &, int max_iterations,
                              double tolerance, double **warm = nullptr);

}    // namespace DEMShell

#endif
