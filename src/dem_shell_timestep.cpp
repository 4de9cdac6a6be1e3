/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Stable time step, see dem_shell_timestep.h.
------------------------------------------------------------------------- */

#include "dem_shell_timestep.h"

#include "atom.h"
#include "lammps.h"
#include "neighbor.h"

#include <algorithm>
#include <cmath>
#include <mpi.h>
#include <vector>

using namespace LAMMPS_NS;

namespace DEMShell {

/* ----------------------------------------------------------------------
   rows: translation (normal, shear springs) and rotation (rotational springs, the shear
   spring's lever d0/2 and its coupling); the same bound as
   demshell.section.critical_timestep
------------------------------------------------------------------------- */

double gershgorin_timestep(LAMMPS *lmp, const EvaluationOrder &order, const double *rows,
                           int nhistory, const Section *sections, bool poisson)
{
  Atom *atom = lmp->atom;
  const int nlocal = atom->nlocal;
  const double *rmass = atom->rmass, *radius = atom->radius;
  int **bondlist = lmp->neighbor->bondlist;
  std::vector<double> row_t(nlocal, 0.0), row_r(nlocal, 0.0);
  for (int p = 0; p < order.size(); p++) {
    const int n = order.bonds[p].n;
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    const double d0 = rows[static_cast<size_t>(p) * nhistory + REF_D0];
    if (!(d0 > 0.0)) continue;
    const Section &sec = sections[type];
    const double coupling = poisson ? 1.0 / (1.0 - sec.nu) : 1.0;
    const double kn = coupling * sec.EA / d0, ks = sec.GA2 / d0;
    const double k_trans = std::max(kn, ks);
    const double k_rot = std::max({sec.GJ, coupling * sec.EIb, sec.EIi}) / d0 + ks * d0 * d0 / 4.0;
    const double k_couple = ks * d0 / 2.0;
    const int ends[2] = {bondlist[n][0], bondlist[n][1]};
    for (int e = 0; e < 2; e++) {
      const int i = ends[e], j = ends[1 - e];
      if (i >= nlocal) continue;
      const double mi = rmass[i], mj = rmass[j];
      const double Ii = sphere_inertia(mi, radius[i]), Ij = sphere_inertia(mj, radius[j]);
      row_t[i] += k_trans / mi + k_trans / std::sqrt(mi * mj) + 2.0 * k_couple / std::sqrt(mi * Ii);
      row_r[i] += k_rot / Ii + k_rot / std::sqrt(Ii * Ij) + 2.0 * k_couple / std::sqrt(Ii * mi);
    }
  }
  double local = 0.0, omega2 = 0.0;
  for (int i = 0; i < nlocal; i++) local = std::max({local, row_t[i], row_r[i]});
  MPI_Allreduce(&local, &omega2, 1, MPI_DOUBLE, MPI_MAX, lmp->world);
  return omega2 > 0.0 ? 2.0 / std::sqrt(omega2) : 0.0;
}

}    // namespace DEMShell
