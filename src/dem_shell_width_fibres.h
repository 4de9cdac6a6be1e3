/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   plastic ludwik ... width_layers M: the Ludwik fibres on an M x N grid over the
   section, M Gauss-Lobatto points y across the width db times the N through the
   thickness, fibre strain (u_n + z theta_b + y theta_i) / d0, so that the in-plane
   bending moment is the fibres' too.

   A column of fibres at y is the 1-D layered section (ludwik_law, ludwik_tangent) with
   the stretch u_n + y theta_i; its N points' states follow the previous column's in the
   history. The section sums the columns with the width weights:
     N = sum_j w_j N_j,  M = sum_j w_j M_j,  M_i = sum_j w_j N_j y_j.
   Elastic, N and M are the 1-D rule's (the weights sum to 1, their first moment is 0)
   and M_i = E h db^3/12 theta_i / d0, the in-plane spring's (3 or more Lobatto points
   integrate y^2 exactly; the fibres' true strain and nominal stress make the tangent
   E (1 - 3 eps) at a strain eps, as for N and M). In plastic flow M_i is bounded by the
   strip's fully plastic moment sigma h db^2 / 4 and interacts with N and M.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_WIDTH_FIBRES_H
#define DEMSHELL_WIDTH_FIBRES_H

#include "dem_shell_material.h"

namespace DEMShell {

// the history as column j's 1-D section sees it: its points at H_LAYERS on
inline double *column_history(const Plasticity &pl, double *hist, int j)
{
  return hist + 2 * j * pl.nlayer;
}
inline const double *column_history(const Plasticity &pl, const double *hist, int j)
{
  return hist + 2 * j * pl.nlayer;
}

// the offset of column j across the width (length)
inline double column_offset(const LawSection &sec, const Plasticity &pl, int j)
{
  return pl.fibre_y[j] * sec.width;
}

/* The section's resultants with the in-plane moment; the recoverable energy adds
   M_i^2 d0 / (2 E h db^3 / 12). */
inline Resultants ludwik_law_2d(const LawSection &sec, const Plasticity &pl, double d0,
                                double inv_d0, double stretch, double theta, double theta_i,
                                double *hist)
{
  double normal = 0.0, moment = 0.0, inplane = 0.0;
  for (int j = 0; j < pl.nwidth; j++) {
    const double y = column_offset(sec, pl, j);
    const Resultants column = ludwik_law(sec, pl, d0, inv_d0, stretch + y * theta_i, theta,
                                         column_history(pl, hist, j));
    normal += pl.weight_y[j] * column.normal;
    moment += pl.weight_y[j] * column.moment;
    inplane += pl.weight_y[j] * column.normal * y;
  }
  Resultants res;
  res.normal = normal;
  res.moment = moment;
  res.inplane = inplane;
  res.energy = 0.5 * d0 *
      (normal * normal * sec.inv_EA + moment * moment * sec.inv_EIb + inplane * inplane / sec.EIi);
  return res;
}

/* The elastic tangent of the section about its state (each column's, ludwik_tangent):
   k = dN/du, dN/dtheta = dM/du, dM/dtheta, dN/dtheta_i = dM_i/du, dM/dtheta_i =
   dM_i/dtheta, dM_i/dtheta_i. Elastic and unstrained, dM_i/dtheta_i is the in-plane
   spring's E h db^3 / (12 d0) and the couplings vanish. */
inline void ludwik_tangent_2d(const LawSection &sec, const Plasticity &pl, double d0,
                              double stretch, double theta, double theta_i, const double *hist,
                              double k[6])
{
  for (int c = 0; c < 6; c++) k[c] = 0.0;
  for (int j = 0; j < pl.nwidth; j++) {
    const double y = column_offset(sec, pl, j), w = pl.weight_y[j];
    double column[3];
    ludwik_tangent(sec, pl, d0, stretch + y * theta_i, theta, column_history(pl, hist, j), column);
    k[0] += w * column[0];
    k[1] += w * column[1];
    k[2] += w * column[2];
    k[3] += w * y * column[0];
    k[4] += w * y * column[1];
    k[5] += w * y * y * column[0];
  }
}

}    // namespace DEMShell

#endif
