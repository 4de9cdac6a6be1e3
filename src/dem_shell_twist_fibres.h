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
   s = 3 G (e - e_p), the same flow stress and the same return in small strain (shear has
   no logarithmic measure here): with 1/n an integer the normal fibres' Halley return,
   four points at a time, else ludwik_return_general. The shear points harden apart from the
   normal fibres at the same depth: the yield surface in (sigma, tau) is a box, as between
   a link's normal fibres and the transverse links. Fully plastic, M_t = db h^2 tau_y
   sum_k w_k |z_k| / h (1/4 for the exact section; 0.244 with 9 points), 1.5 times the
   moment at first yield, as for bending.

   State per point (plastic e_p and flow stress, 0 = virgin) after the last evaluation's
   twist moment and rotation (for the work increment), stored energy, and the elastic
   range with its sums (below), at twist_slot(pl) of the bond's history
   (dem_shell_material.h).
------------------------------------------------------------------------- */

#ifndef DEMSHELL_TWIST_FIBRES_H
#define DEMSHELL_TWIST_FIBRES_H

#include "dem_shell_material.h"

namespace DEMShell {

struct TwistResponse {
  double moment;    // twist moment M_t
  double energy;    // elastic energy the shear points store
};

// Lane by lane, over the points: sum w s zeta, sum w s^2 (s = sqrt3 tau), sum w e_p zeta,
// sum w e_p^2, and the elastic range of the shear (twist_points)
struct TwistSums {
  Vec4 moment, energy, plastic_z, plastic_sq, lo, hi;
};

/* Points k .. k + 4 W - 1 (those below nlayer), W groups of four side by side, at the
   shear `shear` (a point's strain e = shear zeta, zeta = z/h): their returns (with 1/n an
   integer M the normal fibres' ludwik_return_groups, else ludwik_return_general point by
   point), states, sums, and the range of the shear in which every point stays inside its
   yield surface (with the return's tolerance; each bound pulled in by 1e-12 of its
   point's range, far more than the rounding of the return's own check, so that a shear
   inside is elastic there too). */
template <int M, int W>
DEMSHELL_INLINE void twist_points(const Plasticity &pl, double modulus, double inv_modulus,
                                  double shear, int k, double *point, TwistSums &sums)
{
  PointGroups<W> g;
  load_point_groups(pl, k, point, g);
  Vec4 inv_zeta[W], e[W], s[W];
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    inv_zeta[w] = load_part4(pl.fibre_inv_z + k + LANES * w, g.count[w]);
    e[w] = shear * g.zeta[w];
  }
  if constexpr (M == 0) {
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++) {
      double *state = point + 2 * (k + LANES * w);
      for (int l = 0; l < g.count[w]; l++)
        s[w][l] = ludwik_return_general(modulus, pl, e[w][l], state + 2 * l);
      load_point_states(state, g.count[w], g.eps_p[w], g.flow[w]);
    }
  } else if (ludwik_return_groups<M, W>(modulus, pl, e, g.eps_p, g.flow, g.valid, s)) {
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++)
      store_point_states(point + 2 * (k + LANES * w), g.count[w], g.eps_p[w], g.flow[w]);
  }
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    const Vec4 &zeta = g.zeta[w], &weight = g.weight[w], &eps_p = g.eps_p[w];
    sums.moment += weight * s[w] * zeta;
    sums.energy += weight * s[w] * s[w];
    sums.plastic_z += weight * eps_p * zeta;
    sums.plastic_sq += weight * eps_p * eps_p;
    const Vec4 current = blend4(g.flow[w] > 0.0, g.flow[w], splat4(pl.sigma_y));
    const Vec4 reach = ((1.0 + YIELD_TOLERANCE) * inv_modulus) * current;
    const Vec4 a = (eps_p - reach) * inv_zeta[w], b = (eps_p + reach) * inv_zeta[w];
    const Mask4 below = zeta < 0.0;
    const Vec4 lo = blend4(below, b, a), hi = blend4(below, a, b), margin = 1e-12 * (hi - lo);
    // the mid-plane point (e = 0 there: its stress -modulus e_p is within its surface)
    // and the lanes that are no point bound nothing
    const Mask4 bounds = g.valid[w] & (zeta != 0.0);
    sums.lo = blend4(bounds & (lo + margin > sums.lo), lo + margin, sums.lo);
    sums.hi = blend4(bounds & (hi - margin < sums.hi), hi - margin, sums.hi);
  }
}

template <int M>
DEMSHELL_INLINE void twist_sums(const Plasticity &pl, double modulus, double inv_modulus,
                                double shear, double *point, TwistSums &sums)
{
  for (int k = 0; k < pl.nlayer; k += 3 * LANES) {
    const int left = pl.nlayer - k;
    if (left > 2 * LANES)
      twist_points<M, 3>(pl, modulus, inv_modulus, shear, k, point, sums);
    else if (left > LANES)
      twist_points<M, 2>(pl, modulus, inv_modulus, shear, k, point, sums);
    else
      twist_points<M, 1>(pl, modulus, inv_modulus, shear, k, point, sums);
  }
}

/* The twist moment of the shear points at twist rotation theta_t (updates their state).
   Inside the elastic range the last full evaluation recorded, the stresses
   s_k = modulus (shear zeta_k - e_p,k) are linear in the shear and their sums are closed
   forms in three per-bond numbers; outside it every point's return, and the range anew.
   (A bond starts with the range [0, 0] and the sums 0: the virgin state at rest.) */
inline TwistResponse twist_fibres(const LawSection &sec, const Plasticity &pl, double d0,
                                  double inv_d0, double theta_t, double *tw)
{
  const double shear = sec.twist_shear * theta_t * inv_d0;    // e = shear zeta
  const double modulus = sec.G3;
  double moment, energy;    // sums of w s zeta and w s^2, s = sqrt3 tau
  if (shear >= tw[TW_SHEAR_LO] && shear <= tw[TW_SHEAR_HI]) {
    const double plastic_z = tw[TW_PLASTIC_Z];
    moment = modulus * (shear * pl.fibre_z2 - plastic_z);
    energy = modulus * modulus * (shear * (shear * pl.fibre_z2 - 2.0 * plastic_z) + tw[TW_PLASTIC_SQ]);
  } else {
    const Vec4 zero = splat4(0.0);
    TwistSums sums{zero, zero, zero, zero, splat4(-HUGE_VAL), splat4(HUGE_VAL)};
    double *point = tw + TW_POINTS;
    const double inv_modulus = sec.inv_G3;
    with_ludwik_power(pl.ludwik_power, [&](auto m) {
      twist_sums<m()>(pl, modulus, inv_modulus, shear, point, sums);
    });
    moment = lane_sum(sums.moment);
    energy = lane_sum(sums.energy);
    tw[TW_SHEAR_LO] = std::max(std::max(sums.lo[0], sums.lo[1]), std::max(sums.lo[2], sums.lo[3]));
    tw[TW_SHEAR_HI] = std::min(std::min(sums.hi[0], sums.hi[1]), std::min(sums.hi[2], sums.hi[3]));
    tw[TW_PLASTIC_Z] = lane_sum(sums.plastic_z);
    tw[TW_PLASTIC_SQ] = lane_sum(sums.plastic_sq);
  }
  // M_t = db h sum w tau z, tau = s / sqrt3, z = zeta h; the energy, the link's half of
  // the strip's density tau^2 / 2G (its half of the torque), d0 db h sum w s^2 / (12 G)
  return {moment * sec.twist_moment, energy * d0 * sec.twist_energy};
}

}    // namespace DEMShell

#endif
