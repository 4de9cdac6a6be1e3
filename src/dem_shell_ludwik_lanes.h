/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The Ludwik section (ludwik_law with 1/n an integer, no width points) of up to four
   bonds at once, a vector lane each: fibre k of the four bonds in one Vec4. One bond's
   fibres in lanes leave lanes idle (5 fibres take two groups of four, 9 take three);
   four bonds' fibres fill every lane whatever their number.

   Each lane does, operation for operation, what ludwik_law does for its bond: the fibre
   strain, log1p4, the radial return of ludwik_return_groups (whose lanes depend on their
   own inputs only), the nominal stress, and the weighted sums into four partial sums
   (fibre k into sum k mod 4, the fibres in order), added as (s0 + s1) + (s2 + s3):
   ludwik_law's lanes and its reduction. A bond's resultants and state are therefore the
   same bit for bit as ludwik_law's, whatever its companions.

   Elastic fast path. A fibre is elastic at this step when its trial stress
   E (ln(1 + eps) - eps_p) lies within its own yield surface, flow (1 + YIELD_TOLERANCE)
   (sigma_y while virgin): the first thing ludwik_return_groups computes. When no fibre
   of the four bonds yields, the return (Halley's iteration and its bookkeeping) is
   skipped and no state is written back; what is left per fibre is its strain,
   logarithm, trial stress, one compare, and the sums, which the resultants need in the
   elastic range too (true strain, nominal stress: the law is not linear there). The
   check is made fibre by fibre, not at the extreme fibres alone: the strain
   (u + z theta)/d0 is linear in z and ln is increasing, so with a uniform state (every
   fibre virgin, or all with the same eps_p and flow) the trial stress is monotone in z
   and the surfaces bound the rest; but a bond that has yielded carries plastic strains
   and flow stresses that differ from fibre to fibre (the outer fibres yield first and
   most; after a reversal an interior fibre with a lower flow stress, or a plastic strain
   of the other sign, can yield while the surfaces do not), so only each fibre's own
   check is exact, and it costs a compare on values the sums need anyway.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_LUDWIK_LANES_H
#define DEMSHELL_LUDWIK_LANES_H

#include "dem_shell_material.h"

namespace DEMShell {

// What ludwik_lanes takes of up to four bonds, a lane each.
struct LudwikLanes {
  Vec4 stretch, theta, inv_d0;    // the law's stretch and bending rotation, 1 / d0
  double *layer[LANES];           // each bond's fibre states (its history at H_LAYERS)
  Mask4 active;                   // lanes that are bonds (the others: any finite inputs,
                                  // layer a writable scratch of 2 nlayer values)
};

// Bonds of types a and b may share a block: the same fibres, return and stresses (their
// sections may differ in width: the area enters after the sums, bond by bond).
inline bool ludwik_lanes_match(const LawSection &sa, const Plasticity &pa, const LawSection &sb,
                               const Plasticity &pb)
{
  return pa.ludwik_power == pb.ludwik_power && pa.nlayer == pb.nlayer && pa.nwidth == pb.nwidth &&
      pa.sigma_y == pb.sigma_y && pa.K == pb.K && sa.E == sb.E && sa.h == sb.h;
}

// whether a type's bonds may go through ludwik_lanes at all
inline bool ludwik_lanes_apply(const Plasticity &pl)
{
  return pl.ludwik_power > 0 && pl.nwidth == 1;
}

// fibre k's plastic strain and flow stress of the four lanes (each bond's history holds
// them in turn: eps_p, flow of fibre 0, of fibre 1, ...)
DEMSHELL_INLINE void load_fibre_states(double *const layer[LANES], int k, Vec4 &eps_p, Vec4 &flow)
{
#if defined(__AVX__)
  const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(layer[0] + 2 * k)),
                                         _mm_loadu_pd(layer[2] + 2 * k), 1);
  const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(layer[1] + 2 * k)),
                                         _mm_loadu_pd(layer[3] + 2 * k), 1);
  eps_p = (Vec4) _mm256_unpacklo_pd(a, b);
  flow = (Vec4) _mm256_unpackhi_pd(a, b);
#else
  for (int l = 0; l < LANES; l++) {
    eps_p[l] = layer[l][2 * k];
    flow[l] = layer[l][2 * k + 1];
  }
#endif
}

DEMSHELL_INLINE void store_fibre_states(double *const layer[LANES], int k, const Vec4 &eps_p,
                                        const Vec4 &flow)
{
#if defined(__AVX__)
  const __m256d even = _mm256_unpacklo_pd((__m256d) eps_p, (__m256d) flow);    // lanes 0, 2
  const __m256d odd = _mm256_unpackhi_pd((__m256d) eps_p, (__m256d) flow);     // lanes 1, 3
  _mm_storeu_pd(layer[0] + 2 * k, _mm256_castpd256_pd128(even));
  _mm_storeu_pd(layer[2] + 2 * k, _mm256_extractf128_pd(even, 1));
  _mm_storeu_pd(layer[1] + 2 * k, _mm256_castpd256_pd128(odd));
  _mm_storeu_pd(layer[3] + 2 * k, _mm256_extractf128_pd(odd, 1));
#else
  for (int l = 0; l < LANES; l++) {
    layer[l][2 * k] = eps_p[l];
    layer[l][2 * k + 1] = flow[l];
  }
#endif
}

/* Fibres k .. k + W - 1 of the four lanes (ludwik_fibres' arithmetic, see above): their
   stresses and states, their weighted sums into normal[j], moment[j], j = fibre mod 4. */
template <int M, int W>
DEMSHELL_INLINE void ludwik_lane_fibres(const LawSection &sec, const Plasticity &pl,
                                        const LudwikLanes &in, int k, Vec4 *normal, Vec4 *moment)
{
  const Vec4 crush = splat4(CRUSH_STRAIN), one = splat4(1.0);
  Vec4 z[W], eps[W], eps_true[W], eps_p[W], flow[W], sigma[W], stretched[W];
  Mask4 valid[W];
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    z[w] = splat4(pl.fibre_z[k + w]) * sec.h;
    valid[w] = in.active;
    load_fibre_states(in.layer, k + w, eps_p[w], flow[w]);
    eps[w] = (in.stretch + z[w] * in.theta) * in.inv_d0;
    eps[w] = blend4(eps[w] < crush, crush, eps[w]);
    eps_true[w] = log1p4(eps[w]);
    stretched[w] = one / (one + eps[w]);
  }
  if (ludwik_return_groups<M, W>(sec.E, pl, eps_true, eps_p, flow, valid, sigma)) {
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++) store_fibre_states(in.layer, k + w, eps_p[w], flow[w]);
  }
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    const Vec4 nominal = sigma[w] * stretched[w];
    const Vec4 weight = splat4(pl.weight[k + w]);
    const int j = (k + w) % LANES;
    normal[j] += weight * nominal;
    moment[j] += weight * nominal * z[w];
  }
}

template <int M>
DEMSHELL_INLINE void ludwik_lanes_power(const LawSection &sec, const Plasticity &pl,
                                        const LudwikLanes &in, Vec4 &normal, Vec4 &moment)
{
  Vec4 normal_k[LANES], moment_k[LANES];
  for (int j = 0; j < LANES; j++) normal_k[j] = moment_k[j] = splat4(0.0);
  // three fibres side by side, as ludwik_law's groups (their returns interleave)
  for (int k = 0; k < pl.nlayer; k += 3) {
    const int left = pl.nlayer - k;
    if (left >= 3)
      ludwik_lane_fibres<M, 3>(sec, pl, in, k, normal_k, moment_k);
    else if (left == 2)
      ludwik_lane_fibres<M, 2>(sec, pl, in, k, normal_k, moment_k);
    else
      ludwik_lane_fibres<M, 1>(sec, pl, in, k, normal_k, moment_k);
  }
  normal = (normal_k[0] + normal_k[1]) + (normal_k[2] + normal_k[3]);
  moment = (moment_k[0] + moment_k[1]) + (moment_k[2] + moment_k[3]);
}

/* The fibre sums of the four lanes' sections, sum_k w_k sigma_k / (1 + eps_k) and the
   same times z_k (ludwik_section_resultants turns a lane's into its resultants); updates
   the active lanes' fibre states. pl.ludwik_power > 0 (see ludwik_lanes_apply). */
inline void ludwik_lanes(const LawSection &sec, const Plasticity &pl, const LudwikLanes &in,
                         Vec4 &normal, Vec4 &moment)
{
  with_ludwik_power(pl.ludwik_power, [&](auto m) {
    if constexpr (m() > 0) ludwik_lanes_power<m()>(sec, pl, in, normal, moment);
  });
}

}    // namespace DEMShell

#endif
