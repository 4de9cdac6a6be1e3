/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   plastic ludwik ... twist plastic: the twist moment from shear fibres through the
   thickness, so that a plate's twisting yields as its bending does (the paper keeps the
   twist spring elastic).

   The link's twist spring k_t = G db h^3 / (6 d0) is half the strip's torsional
   stiffness (the other half is the transverse links'); at a depth z the twist rate
   theta_t / d0 shears the plate by gamma = 2 z theta_t / d0, the shear stress
   tau = G (gamma - gamma_p) gives the strip's torque 2 db h sum_k w_k tau_k z_k and the
   link its half, M_t = db h sum_k w_k tau_k z_k, with half the energy, d0 db h sum_k w_k
   tau_k^2 / 4G (the law's Gauss-Lobatto points, which integrate z^2 exactly: elastic,
   M_t = k_t theta_t and the energy k_t theta_t^2 / 2).

   Each point yields by von Mises in pure shear, sqrt3 |tau| = sigma_y + K alpha^n, with the
   equivalent plastic strain alpha accumulating |d gamma_p| / sqrt3. In the variables
   s = sqrt3 tau and e = gamma / sqrt3 this is the 1-D Ludwik fibre with modulus 3 G,
   s = 3 G (e - e_p), the same flow stress and the same return (ludwik_return_general, small
   strain: shear has no logarithmic measure here). The shear points harden apart from the
   normal fibres at the same depth: the yield surface in (sigma, tau) is a box, as between
   a link's normal fibres and the transverse links. Fully plastic, M_t = db h^2 tau_y
   sum_k w_k |z_k| / h (1/4 for the exact section; 0.244 with 9 points), 1.5 times the
   moment at first yield, as for bending.

   State per point (plastic e_p and flow stress, 0 = virgin) after the last evaluation's
   twist moment and rotation (for the work increment) and stored energy, at
   twist_slot(pl) of the bond's history (dem_shell_material.h).
------------------------------------------------------------------------- */

#ifndef DEMSHELL_TWIST_FIBRES_H
#define DEMSHELL_TWIST_FIBRES_H

#include "dem_shell_material.h"

namespace DEMShell {

constexpr double SQRT3 = 1.7320508075688772;

struct TwistResponse {
  double moment;    // twist moment M_t
  double energy;    // elastic energy the shear points store
};

// The twist moment of the shear points at twist rotation theta_t (updates their state).
inline TwistResponse twist_fibres(const LawSection &sec, const Plasticity &pl, double d0,
                                  double inv_d0, double theta_t, double *twist_hist)
{
  const double G = sec.E / (2.0 * (1.0 + sec.nu));
  const double rate = 2.0 * theta_t * inv_d0 / SQRT3;    // e = rate z
  double moment = 0.0, energy = 0.0;
  double *point = twist_hist + TW_POINTS;
  for (int k = 0; k < pl.nlayer; k++) {
    const double z = pl.fibre_z[k] * sec.h;
    const double tau = ludwik_return_general(3.0 * G, pl, rate * z, point + 2 * k) / SQRT3;
    moment += pl.weight[k] * tau * z;
    energy += pl.weight[k] * tau * tau;
  }
  // the link's half of the strip's energy density tau^2 / 2G (its half of the torque)
  return {moment * sec.area, energy * sec.area * d0 / (4.0 * G)};
}

}    // namespace DEMShell

#endif
