/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Material laws of the normal and out-of-plane bending springs (paper sections 2.2, 4):

   PERFECT  elastic-perfectly-plastic normal spring (yield stress sigma_y), and the
            bending spring whose monotonic curve is the rectangular section's
            M = M_y (1.5 - 0.5 (theta_y/theta)^2) (eq. 10), with elastic unloading and
            isotropic hardening on the backbone: the state is the plastic rotation
            theta_p and the backbone rotation theta* reached so far.
   LUDWIK   N Gauss-Lobatto points through the thickness, each a 1-D elastoplastic
            fibre in true strain and true stress with Ludwik hardening
            sigma~ = sigma_y + K alpha^n (eqs. 14-19, radial return), fibre strain
            (u_n + z theta_b)/d0; N and M integrate the nominal stress sigma~/(1+eps)
            over the initial section (Fig. 7), so normal force and bending couple.
   J2       the same N fibres, each a point of a plane-stress von Mises (J2) flow-theory
            material with Ludwik hardening on the equivalent plastic strain: the fibre's
            own strain (u_n + z theta_b)/d0 and the transverse strain eps_y + z kappa_y of
            fix dem/shell/poisson (the transverse links' total strain and curvature) enter
            one return mapping, which couples the two directions in plastic flow (see
            j2_return). Without transverse links it is the LUDWIK fibre.

   LUDWIK with width_layers M > 1: the fibres on an M x N grid over the section, so that
   in-plane bending is plastic too (dem_shell_width_fibres.h).

   LUDWIK with twist plastic: the twist moment from shear points through the thickness
   (dem_shell_twist_fibres.h).

   Shear, and unless these options say otherwise twist and in-plane bending, stay elastic
   (paper).
   Fracture, in every law with a fracture strain, when the most stretched fibre reaches
   it: (|r| - d0 + |theta_b| h/2 [+ |theta_i| db/2 with width_layers]) / d0 >= eps_f,
   which is eq. 9 without bending and eq. 11 without stretch.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_MATERIAL_H
#define DEMSHELL_MATERIAL_H

#include "dem_shell_math.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace DEMShell {

constexpr int MAX_LAYERS = 64;
constexpr int MAX_WIDTH_LAYERS = 16;
constexpr double SQRT3 = 1.7320508075688772;

// A state returned to the yield surface sits on it to round-off; re-evaluating the same
// configuration (the setup of a continued run evaluates the step a restart was written
// at once more) must then find it elastic, so yield needs this relative excess.
constexpr double YIELD_TOLERANCE = 1e-12;

// Per bond type law and fracture parameters: the law's input coefficients (parsed and
// checked by its entry in dem_shell_laws.h) and the data derived from them.
struct Plasticity {
  int law;                       // index of the law in DEMShell::Laws (0: elastic)
  double sigma_y;                // yield stress
  double K, n;                   // Ludwik hardening coefficient and exponent
  double eps_f;                  // fracture strain, <= 0 for none
  int nlayer = 9;                // Ludwik: fibres (points) through the thickness
  int ludwik_power;              // Ludwik: 1/n when an integer (ludwik_integer_power), else 0
  double fibre_z[MAX_LAYERS];    // fibre positions z/h in [-1/2, 1/2]
  double weight[MAX_LAYERS];     // weights, summing to 1
  double fibre_inv_z[MAX_LAYERS];    // 1 / fibre_z, 0 at the mid-plane
  double fibre_z2;               // sum_k weight_k fibre_z_k^2 (1/12 with Lobatto's points)
  int nwidth = 1;                // Ludwik: points across the width (1: in-plane bending elastic)
  double fibre_y[MAX_WIDTH_LAYERS];    // their positions y/db in [-1/2, 1/2]
  double weight_y[MAX_WIDTH_LAYERS];   // and weights, summing to 1
  bool twist_plastic = false;    // Ludwik: the twist moment from shear points (else the spring)
};

// Plastic history after the 9 reference values (see dem_shell_kernel.h).
enum {
  H_WORK = 9,          // work done on the bond by its law's resultants (normal force,
                       // bending moment; in-plane and twist moments when plastic)
  H_MAXSTRAIN = 10,    // largest fibre strain reached
  H_LAST_N = 11,       // normal force, bending moment, stretch and rotation of the last
  H_LAST_M = 12,       // evaluation, for the work increment
  H_LAST_U = 13,
  H_LAST_THETA = 14,
  H_EPSP = 15,         // PERFECT: plastic strain of the normal spring
  H_THETAP = 16,       // PERFECT: plastic bending rotation
  H_THETASTAR = 17,    // PERFECT: backbone rotation reached (theta_y when virgin)
  H_BACKBONE_P = 18,   // PERFECT: backbone's plastic rotation at H_THETASTAR (0 when virgin)
  H_LAYERS = 15        // LUDWIK: per point true plastic strain and current flow stress;
                       // J2: per point J2_STRIDE values, see j2_return
};

// LUDWIK with width_layers: after the nwidth x nlayer points, the in-plane moment and
// rotation of the last evaluation (for the work increment)
enum { IN_LAST_M = 0, IN_LAST_THETA = 1, IN_SLOTS = 2 };
inline int inplane_slot(const Plasticity &pl) { return H_LAYERS + 2 * pl.nlayer * pl.nwidth; }

// LUDWIK with twist plastic: after those, the twist moment and rotation of the last
// evaluation, the energy its shear points store, the range of the shear in which every
// point stays elastic and the points' sums sum_k w_k e_p,k zeta_k and sum_k w_k e_p,k^2
// (the elastic moment and energy in closed form), and per point the plastic strain and
// flow stress (dem_shell_twist_fibres.h)
enum {
  TW_LAST_M = 0,
  TW_LAST_THETA = 1,
  TW_ENERGY = 2,
  TW_SHEAR_LO = 3,
  TW_SHEAR_HI = 4,
  TW_PLASTIC_Z = 5,
  TW_PLASTIC_SQ = 6,
  TW_POINTS = 7
};
inline int twist_slot(const Plasticity &pl)
{
  return inplane_slot(pl) + (pl.nwidth > 1 ? IN_SLOTS : 0);
}

// J2: values per through-thickness point: the plastic strains along the link and across
// it, the equivalent plastic strain and the current flow stress. The first two slots are
// laid out as a LUDWIK point's (plastic strain, flow stress), so that the 1-D fallback of
// a bond without transverse links reads them alike.
enum { J2_EPX = 0, J2_FLOW = 1, J2_EPY = 2, J2_ALPHA = 3, J2_STRIDE = 4 };

// Gauss-Lobatto points and weights on [-1/2, 1/2]: both surfaces are points, so fracture
// and first yield are seen where they start; exact for elastic bending from 3 points.
inline void lobatto_rule(int n, double *z, double *weight)
{
  const double pi = 3.14159265358979323846;
  const int m = n - 1;    // interior points are the roots of P'_m
  for (int i = 0; i < n; i++) {
    double x = -std::cos(pi * i / m);
    if (i > 0 && i < m) {
      for (int it = 0; it < 100; it++) {
        // P_m, P'_m, P''_m by recurrence
        double p0 = 1.0, p1 = x;
        for (int k = 2; k <= m; k++) {
          const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        const double dp = m * (x * p1 - p0) / (x * x - 1.0);
        const double d2p = (2.0 * x * dp - m * (m + 1.0) * p1) / (1.0 - x * x);
        const double dx = dp / d2p;
        x -= dx;
        if (std::fabs(dx) < 1e-16) break;
      }
    }
    double p0 = 1.0, p1 = x;
    for (int k = 2; k <= m; k++) {
      const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    z[i] = 0.5 * x;
    weight[i] = 0.5 * 2.0 / (m * (m + 1.0) * p1 * p1);
  }
}

// Resultants of the normal and bending springs: normal force (tension > 0), bending
// moment, and their recoverable energy. Updates the plastic state; the dissipated work
// is the bond's work less this energy (see bond_response).
struct Resultants {
  double normal, moment, energy;
  double inplane = 0.0;      // in-plane bending moment (laws with width points only)
};

// Section constants the laws need (set from the bond type, see dem_shell_kernel.h).
struct LawSection {
  double E, nu, area, h;
  double width;              // db
  double inv_EA, inv_EIb;    // 1 / (E area), 1 / (E db h^3 / 12)
  double EIi;                // E h db^3 / 12, the in-plane spring's ki d0
  double yield_curvature;    // perfect: 2 sigma_y / (E h), theta_y = yield_curvature d0
  // twist plastic (dem_shell_twist_fibres.h): the points' modulus 3 G and its inverse, the
  // shear per twist rate 2 h / sqrt3, the moment per sum_k w_k s_k zeta_k, h db h / sqrt3,
  // and the energy per d0 sum_k w_k s_k^2, db h / (12 G)
  double G3, inv_G3, twist_shear, twist_moment, twist_energy;
};

// rotation on the backbone less its elastic part, at backbone rotation t >= theta_y:
// t - M(t)/k_b with M(t) = k_b theta_y (1.5 - 0.5 (theta_y / t)^2)  (eq. 10 times k_b t)
inline double backbone_plastic_rotation(double theta_y, double t)
{
  const double r = theta_y / t;
  return t - theta_y * (1.5 - 0.5 * r * r);
}

inline Resultants perfect_law(const LawSection &sec, const Plasticity &pl, double d0,
                              double inv_d0, double kb, double stretch, double theta,
                              double *hist)
{
  Resultants res;
  // normal spring: radial return in nominal strain
  const double eps = stretch * inv_d0;
  double sigma = sec.E * (eps - hist[H_EPSP]);
  if (std::fabs(sigma) > pl.sigma_y * (1.0 + YIELD_TOLERANCE)) {
    const double s = sigma > 0.0 ? 1.0 : -1.0;
    const double deps = (std::fabs(sigma) - pl.sigma_y) / sec.E;
    hist[H_EPSP] += s * deps;
    // the elastic law's own expression: re-evaluating this state gives the same stress
    sigma = sec.E * (eps - hist[H_EPSP]);
  }
  res.normal = sigma * sec.area;

  // bending spring: the trial state, elastic from the plastic rotation, reaches the
  // backbone at theta_p* + |theta - theta_p| (theta_p* the backbone's plastic rotation
  // at theta*); plastic if that is beyond theta*, and then on the backbone there
  const double theta_star = hist[H_THETASTAR];
  const double elastic = theta - hist[H_THETAP];
  const double theta_trial = hist[H_BACKBONE_P] + std::fabs(elastic);
  if (theta_trial > theta_star * (1.0 + YIELD_TOLERANCE)) {
    const double s = elastic > 0.0 ? 1.0 : -1.0;
    const double plastic = backbone_plastic_rotation(sec.yield_curvature * d0, theta_trial);
    hist[H_THETAP] = theta - s * (theta_trial - plastic);
    hist[H_THETASTAR] = theta_trial;
    hist[H_BACKBONE_P] = plastic;
  }
  res.moment = kb * (theta - hist[H_THETAP]);
  res.energy = 0.5 * d0 * (res.normal * res.normal * sec.inv_EA + res.moment * res.moment * sec.inv_EIb);
  return res;
}

/* Radial return of one Ludwik fibre in true strain; returns the true stress. The state
   is the plastic strain and the flow stress sigma_y + K alpha^n (0 = virgin, i.e.
   sigma_y), so that the elastic check costs no pow().

   Plastic flow solves for the hardening variable q = alpha^n of the new state, with
   p = (flow - sigma_y) / K that of the old one (alpha = p^m, m = 1/n): the stress of
   the returned state, |trial| - E (q^m - p^m), equals its flow stress sigma_y + K q,
       F(q) = (q - p) (E S(q) + K) - f = 0,  S(q) = (q^m - p^m)/(q - p) = sum q^j p^(m-1-j),
   f = |trial| - flow the excess over the yield surface. When m is an integer M (n = 1,
   1/2, ..., 1/8; the paper's 0.2 is M = 5), F is a polynomial, increasing and convex for
   q >= p >= 0, and no pow() is needed: Halley's method from q = p (ludwik_return_groups,
   fibres four at a time), accepted when the stated bound of its remaining error is below
   1e-15 of the flow stress (one step in steady plastic flow), the plastic increment
   q^m - p^m by its Taylor series at the last iterate (q + delta is never rounded, so the
   increment keeps the digits q would lose). Other exponents (M = 0) keep a safeguarded
   Newton iteration on the plastic increment, one pow() per iteration and one for alpha
   (ludwik_return_general). */
constexpr int LUDWIK_MAX_POWER = 8;

/* f(std::integral_constant<int, M>{}) with M = power for 1 .. LUDWIK_MAX_POWER, M = 0
   (the general exponent) otherwise: the instantiations of the Ludwik kernels, one per
   integer 1/n (ludwik_integer_power). */
template <class F> DEMSHELL_INLINE decltype(auto) with_ludwik_power(int power, F &&f)
{
  static_assert(LUDWIK_MAX_POWER == 8, "one case per integer power");
  switch (power) {
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    case 7: return f(std::integral_constant<int, 7>{});
    case 8: return f(std::integral_constant<int, 8>{});
    default: return f(std::integral_constant<int, 0>{});
  }
}

// m = 1/n if that is an integer 1..LUDWIK_MAX_POWER and m n rounds to 1 (n is 1/m to
// within an ulp, which changes the hardening by less than an ulp), else 0
inline int ludwik_integer_power(double n)
{
  if (!(n > 0.0)) return 0;
  const double m = std::nearbyint(1.0 / n);
  return (m >= 1.0 && m <= LUDWIK_MAX_POWER && m * n == 1.0) ? static_cast<int>(m) : 0;
}

// the general exponent (1/n not an integer): a safeguarded Newton iteration on the
// plastic increment, one pow() per iteration and one for alpha
inline double ludwik_return_general(double E, const Plasticity &pl, double eps_true,
                                    double *state)
{
  double &eps_p = state[0], &flow = state[1];
  const double trial = E * (eps_true - eps_p);
  const double current = flow > 0.0 ? flow : pl.sigma_y;
  const double f = std::fabs(trial) - current;
  if (f <= YIELD_TOLERANCE * current) return trial;
  const double alpha = (flow > pl.sigma_y && pl.K > 0.0)
      ? std::pow((flow - pl.sigma_y) / pl.K, 1.0 / pl.n) : 0.0;
  // g(d) = |trial| - E d - sigma_y - K (alpha + d)^n: decreasing, root in (0, f/E];
  // safeguarded Newton, one pow() per iteration, to a stress residual of 1e-14
  const double target = std::fabs(trial);
  double lo = 0.0, hi = f / E;
  // tangent K n alpha^(n-1) = n (flow - sigma_y) / alpha gives the first guess
  double d = alpha > 0.0 ? f / (E + pl.n * (flow - pl.sigma_y) / alpha) : hi;
  double hardening = 0.0;
  for (int it = 0; it < 50; it++) {
    const double a = alpha + d;
    hardening = pl.K * std::pow(a, pl.n);
    const double g = target - E * d - pl.sigma_y - hardening;
    if (std::fabs(g) <= 1e-14 * (pl.sigma_y + hardening)) break;
    if (g > 0.0) lo = d;
    else hi = d;
    const double dg = -E - (a > 0.0 ? pl.n * hardening / a : 0.0);
    double next = d - g / dg;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    d = next;
  }
  const double s = trial > 0.0 ? 1.0 : -1.0;
  eps_p += s * d;
  const double sigma = E * (eps_true - eps_p);
  flow = std::fabs(sigma);
  return sigma;
}

/* The radial return of W groups of four fibres side by side (see above; the groups'
   iterations interleave, which hides the latency of each), 1/n = M an integer. The
   fibres that do not yield (and the lanes that are no fibre, valid = 0) keep their
   state and get the trial stress; the others iterate until each has converged, and
   then keep their iterate (so that each lane's result depends on its own inputs only).
   Updates eps_p and flow, writes the true stresses; returns whether any fibre yielded
   (if none did, eps_p and flow are as they were). */
template <int M, int W>
DEMSHELL_INLINE bool ludwik_return_groups(double E, const Plasticity &pl, const Vec4 *eps_true,
                                          Vec4 *eps_p, Vec4 *flow, const Mask4 *valid,
                                          Vec4 *sigma)
{
  static_assert(M >= 1 && M <= LUDWIK_MAX_POWER, "1/n must be an integer 1..LUDWIK_MAX_POWER");
  const Vec4 zero = splat4(0.0), sigma_y = splat4(pl.sigma_y);
  Vec4 trial[W], current[W], f[W];
  Mask4 yield[W], any_yield = {0, 0, 0, 0};
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    trial[w] = E * (eps_true[w] - eps_p[w]);
    current[w] = blend4(flow[w] > 0.0, flow[w], sigma_y);
    const Vec4 excess = abs4(trial[w]) - current[w];
    yield[w] = valid[w] & (excess > YIELD_TOLERANCE * current[w]);
    any_yield |= yield[w];
    // the excess, 0 where nothing yields: those lanes stay at q = p = 0, d = 0
    f[w] = blend4(yield[w], excess, zero);
  }
  if (!any4(any_yield)) {
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++) sigma[w] = trial[w];
    return false;
  }
  Vec4 d[W];
  if (!(pl.K > 0.0)) {
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++) d[w] = f[w] / E;    // no hardening: back to sigma_y
  } else {
    const double K = pl.K, inv_K = 1.0 / K, Em = E * M;
    /* Halley's method on F, whose derivatives are F' = E M q^(M-1) + K, F" = E M (M-1)
       q^(M-2), F"' = E M (M-1) (M-2) q^(M-3): from q, the step delta to the root errs
       by (F"^2 / (4 F'^2) - F"' / (6 F')) delta^3, and q^m - p^m at q + delta, by its
       Taylor series to delta^2, by C(M,3) q^(M-3) delta^3: in all, in stress, at most
       E M ((M-1)^2 / 4 + (M-1)(M-2) / 6) q^(M-3) |delta|^3. Accepted when that is below
       1e-15 of the flow stress; q + delta is never rounded to a double, so the increment
       keeps the digits that q would lose (dq^m/dq = M q^(M-1) reaches M). */
    const double bound = E * M * (0.25 * (M - 1) * (M - 1) + (M - 1) * (M - 2) / 6.0);
    const double tolerance = 1e-15;
    Vec4 p[W], pk[W][M], q[W], s[W], q2[W], q1[W], delta[W];
    Mask4 active[W];
    /* at q[w], in the lanes of `lanes` (the others keep theirs, so that each lane's
       values come from one evaluation, whatever its companions do): S(q) = sum_j q^j
       p^(M-1-j) by Horner, q^(M-2), q^(M-1), Halley's step; returns where its error
       bound exceeds the tolerance */
    auto evaluate = [&](int w, const Mask4 &lanes) {
      Vec4 r = splat4(1.0);
      for (int j = 1; j < M; j++) r = r * q[w] + pk[w][j];
      const Vec4 g = (q[w] - p[w]) * (E * r + K) - f[w];
      Vec4 t = splat4(1.0);
      for (int j = 2; j < M; j++) t *= q[w];
      const Vec4 t2 = (M > 1) ? t : zero, t1 = (M > 1) ? t * q[w] : splat4(1.0);
      const Vec4 d1 = Em * t1 + K, d2 = (Em * (M - 1)) * t2;
      const Vec4 step = (-2.0 * g * d1) / (2.0 * d1 * d1 - g * d2);
      s[w] = blend4(lanes, r, s[w]);
      q2[w] = blend4(lanes, t2, q2[w]);
      q1[w] = blend4(lanes, t1, q1[w]);
      delta[w] = blend4(lanes, step, delta[w]);
      const Vec4 size = abs4(step);
      return lanes & (Mask4)(bound * t2 * size * size * size >
                             tolerance * (pl.sigma_y + K * q[w]) * q[w]);
    };
    Mask4 any_far = {0, 0, 0, 0}, any_active = {0, 0, 0, 0};
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++) {
      p[w] = blend4(yield[w] & (current[w] > sigma_y), (current[w] - sigma_y) * inv_K, zero);
      pk[w][0] = splat4(1.0);
      for (int j = 1; j < M; j++) pk[w][j] = pk[w][j - 1] * p[w];
      // Halley's step from p, where F = -f
      const Vec4 d1 = Em * pk[w][M - 1] + K;
      const Vec4 d2 = (M > 1) ? (Em * (M - 1)) * pk[w][M > 1 ? M - 2 : 0] : zero;
      q[w] = p[w] + (2.0 * f[w] * d1) / (2.0 * d1 * d1 + f[w] * d2);
      s[w] = q2[w] = q1[w] = delta[w] = zero;
      active[w] = evaluate(w, yield[w]);
      // far past the root (F(q) > f): a large step, mostly elastic strain, which the
      // expansion at p, mostly hardening, misjudged
      any_far |= (q[w] - p[w]) * (E * s[w] + K) > 2.0 * f[w];
      any_active |= active[w];
    }
    if (any4(any_far)) {
      // q^m - p^m <= f/E bounds the root from the right, closer there, at one pow()
      any_active = Mask4{0, 0, 0, 0};
      DEMSHELL_UNROLL
      for (int w = 0; w < W; w++) {
        const Mask4 far = (q[w] - p[w]) * (E * s[w] + K) > 2.0 * f[w];
        if (any4(far)) {
          for (int l = 0; l < LANES; l++)
            if (far[l])
              q[w][l] = std::min(q[w][l], std::pow(pk[w][M - 1][l] * p[w][l] + f[w][l] / E, 1.0 / M));
          active[w] = evaluate(w, far & yield[w]) | (active[w] & ~far);
        }
        any_active |= active[w];
      }
    }
    // rarely (large steps): Halley's iteration until the bound holds
    for (int it = 0; it < 50 && any4(any_active); it++) {
      any_active = Mask4{0, 0, 0, 0};
      DEMSHELL_UNROLL
      for (int w = 0; w < W; w++) {
        if (!any4(active[w])) continue;
        const Vec4 next = q[w] + delta[w];
        q[w] = blend4(active[w], blend4(next < p[w], p[w], next), q[w]);
        any_active |= active[w] = evaluate(w, active[w]);
      }
    }
    // q^m - p^m at the root q + delta: (q - p) S(q) + M q^(M-1) delta + C(M,2) q^(M-2) delta^2
    DEMSHELL_UNROLL
    for (int w = 0; w < W; w++)
      d[w] = (q[w] - p[w]) * s[w] +
          delta[w] * (double(M) * q1[w] + (0.5 * M * (M - 1)) * q2[w] * delta[w]);
  }
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    const Vec4 sign = blend4(trial[w] > 0.0, splat4(1.0), splat4(-1.0));
    eps_p[w] = blend4(yield[w], eps_p[w] + sign * d[w], eps_p[w]);
    // the elastic law's own expression, so that re-evaluating this state is elastic and
    // gives the same stress bit for bit; it equals the flow stress to the residual
    sigma[w] = E * (eps_true[w] - eps_p[w]);
    flow[w] = blend4(yield[w], abs4(sigma[w]), flow[w]);
  }
  return true;
}

/* Nominal fibre strain below which a fibre counts as crushed: it keeps the state and
   stress it has there. The true strain ln(1 + eps) and the nominal stress
   sigma / (1 + eps) have no limit at zero length, where links end up when folds pass
   through each other (no self-contact); their growing stiffness would also outrun any
   time step on the way. */
constexpr double CRUSH_STRAIN = -0.5;

#if defined(__clang__)
#define DEMSHELL_SHUFFLE2(a, b, i, j, k, l) __builtin_shufflevector(a, b, i, j, k, l)
#else
#define DEMSHELL_SHUFFLE2(a, b, i, j, k, l) __builtin_shuffle(a, b, Mask4{i, j, k, l})
#endif

/* The states of `count` (<= 4) consecutive points of one section, a lane each: a
   section's history holds them in turn (eps_p, flow of point 0, of point 1, ...); lanes
   beyond count are 0 (virgin). */
DEMSHELL_INLINE void load_point_states(const double *state, int count, Vec4 &eps_p, Vec4 &flow)
{
  if (count == LANES) {
    const Vec4 lo = load4(state), hi = load4(state + 4);
    eps_p = DEMSHELL_SHUFFLE2(lo, hi, 0, 2, 4, 6);
    flow = DEMSHELL_SHUFFLE2(lo, hi, 1, 3, 5, 7);
  } else {
    eps_p = flow = splat4(0.0);
    for (int l = 0; l < count; l++) {
      eps_p[l] = state[2 * l];
      flow[l] = state[2 * l + 1];
    }
  }
}

DEMSHELL_INLINE void store_point_states(double *state, int count, const Vec4 &eps_p,
                                        const Vec4 &flow)
{
  if (count == LANES) {
    store4(state, DEMSHELL_SHUFFLE2(eps_p, flow, 0, 4, 1, 5));
    store4(state + 4, DEMSHELL_SHUFFLE2(eps_p, flow, 2, 6, 3, 7));
  } else {
    for (int l = 0; l < count; l++) {
      state[2 * l] = eps_p[l];
      state[2 * l + 1] = flow[l];
    }
  }
}

#undef DEMSHELL_SHUFFLE2

/* W groups of four consecutive points of a section from point k (those below nlayer), a
   lane each: how many in each group, their lanes, depths z/h, weights and states (the
   section's history from `state`); lanes beyond are 0. */
template <int W> struct PointGroups {
  int count[W];
  Mask4 valid[W];
  Vec4 zeta[W], weight[W], eps_p[W], flow[W];
};

template <int W>
DEMSHELL_INLINE void load_point_groups(const Plasticity &pl, int k, const double *state,
                                       PointGroups<W> &g)
{
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    const int first = k + LANES * w;
    g.count[w] = std::max(0, std::min(LANES, pl.nlayer - first));
    g.valid[w] = Mask4{0, 1, 2, 3} < g.count[w];
    g.zeta[w] = load_part4(pl.fibre_z + first, g.count[w]);
    g.weight[w] = load_part4(pl.weight + first, g.count[w]);
    load_point_states(state + 2 * first, g.count[w], g.eps_p[w], g.flow[w]);
  }
}

/* Fibres k .. k + 4 W - 1 of the layered section (those below nlayer), W groups of four
   side by side: their stresses, updated states, and their weighted sums added to
   normal4 and moment4 (lane by lane, the groups in order). */
template <int M, int W>
DEMSHELL_INLINE void ludwik_fibres(const LawSection &sec, const Plasticity &pl, double inv_d0,
                                   double stretch, double theta, int k, double *layer,
                                   Vec4 &normal4, Vec4 &moment4)
{
  const Vec4 crush = splat4(CRUSH_STRAIN), one = splat4(1.0);
  PointGroups<W> g;
  load_point_groups(pl, k, layer, g);
  Vec4 z[W], eps[W], eps_true[W], sigma[W], stretched[W];
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    z[w] = g.zeta[w] * sec.h;
    eps[w] = (stretch + z[w] * theta) * inv_d0;
    eps[w] = blend4(eps[w] < crush, crush, eps[w]);
    eps_true[w] = log1p4(eps[w]);
    stretched[w] = one / (one + eps[w]);    // off the return's path
  }
  // when no fibre yields, the states stay as they are: nothing to write back
  const bool yielded =
      ludwik_return_groups<M, W>(sec.E, pl, eps_true, g.eps_p, g.flow, g.valid, sigma);
  DEMSHELL_UNROLL
  for (int w = 0; w < W; w++) {
    const Vec4 nominal = sigma[w] * stretched[w];
    normal4 += g.weight[w] * nominal;
    moment4 += g.weight[w] * nominal * z[w];
    if (yielded) store_point_states(layer + 2 * (k + LANES * w), g.count[w], g.eps_p[w], g.flow[w]);
  }
}

// the layered section's resultants from its fibre sums sum_k w_k sigma_k / (1 + eps_k)
// and the same times z_k
DEMSHELL_INLINE Resultants ludwik_section_resultants(const LawSection &sec, double d0,
                                                     double normal, double moment)
{
  Resultants res;
  res.normal = normal * sec.area;
  res.moment = moment * sec.area;
  res.energy = 0.5 * d0 * (res.normal * res.normal * sec.inv_EA + res.moment * res.moment * sec.inv_EIb);
  return res;
}

/* Resultants of the layered section: with 1/n = M an integer the fibres four at a time,
   up to three groups side by side; with the general exponent (M = 0) one at a time.
   Each fibre's stress depends on its own strain and state only; the weighted sums run
   over lanes, then across them in a fixed order. */
template <int M>
DEMSHELL_INLINE Resultants ludwik_law_power(const LawSection &sec, const Plasticity &pl,
                                            double d0, double inv_d0, double stretch,
                                            double theta, double *hist)
{
  double normal = 0.0, moment = 0.0;
  double *layer = hist + H_LAYERS;
  if constexpr (M == 0) {
    for (int k = 0; k < pl.nlayer; k++) {
      const double z = pl.fibre_z[k] * sec.h;
      const double eps = std::max((stretch + z * theta) * inv_d0, CRUSH_STRAIN);
      const double sigma =
          ludwik_return_general(sec.E, pl, std::log1p(eps), layer + 2 * k) / (1.0 + eps);
      normal += pl.weight[k] * sigma;
      moment += pl.weight[k] * sigma * z;
    }
  } else {
    Vec4 normal4 = splat4(0.0), moment4 = splat4(0.0);
    for (int k = 0; k < pl.nlayer; k += 3 * LANES) {
      const int left = pl.nlayer - k;
      if (left > 2 * LANES)
        ludwik_fibres<M, 3>(sec, pl, inv_d0, stretch, theta, k, layer, normal4, moment4);
      else if (left > LANES)
        ludwik_fibres<M, 2>(sec, pl, inv_d0, stretch, theta, k, layer, normal4, moment4);
      else
        ludwik_fibres<M, 1>(sec, pl, inv_d0, stretch, theta, k, layer, normal4, moment4);
    }
    normal = lane_sum(normal4);
    moment = lane_sum(moment4);
  }
  return ludwik_section_resultants(sec, d0, normal, moment);
}

inline Resultants ludwik_law(const LawSection &sec, const Plasticity &pl, double d0,
                             double inv_d0, double stretch, double theta, double *hist)
{
  return with_ludwik_power(pl.ludwik_power, [&](auto m) {
    return ludwik_law_power<m()>(sec, pl, d0, inv_d0, stretch, theta, hist);
  });
}

/* J2 (von Mises) plane-stress return mapping of one point, normal components only.

   Strains are true (logarithmic): ex along the link, ey across it. The in-plane shear
   stress is not part of the point (the link's shear spring carries shear, elastically,
   as in the paper), so the point is the plane-stress state (sx, sy, 0):

     sigma = C (eps - eps_p),  C = E/(1-nu^2) [[1, nu], [nu, 1]]
     f = sbar - flow(alpha),   sbar^2 = sx^2 - sx sy + sy^2,
     flow(alpha) = sigma_y + K alpha^n  (Ludwik, alpha = equivalent plastic strain)
     d eps_p = dgamma P sigma,  P = 1/3 [[2, -1], [-1, 2]],  d alpha = dgamma (2/3) sbar

   Backward Euler (Simo and Taylor 1986): C and P share the eigenvectors (1, 1)/sqrt2
   and (1, -1)/sqrt2, so with s+ = (sx + sy)/sqrt2 and s- = (sx - sy)/sqrt2 the returned
   stress is s+ = s+trial / (1 + dgamma E/(3 (1 - nu))), s- = s-trial / (1 + dgamma 2G),
   and sbar^2 = s+^2/2 + 3 s-^2/2. One scalar equation remains,

     g(dgamma) = sbar(dgamma) - flow(alpha + (2/3) dgamma sbar(dgamma)) = 0,

   decreasing in dgamma, with its root in (0, (sbar_trial/sigma_y - 1) / (E/(3 (1-nu))))
   (at that end sbar <= sigma_y): safeguarded Newton, bisection when a step leaves the
   bracket, to a stress residual of 1e-14. In uniaxial stress (sy = 0) this is the 1-D
   LUDWIK fibre: alpha = |eps_px| and sx = flow(alpha).

   state = [eps_px, flow, eps_py, alpha] (J2_*); flow 0 means virgin (sigma_y).
   Returns sx and writes sy. As in the Ludwik returns the returned state is stored through the
   elastic law's own expression (plastic strains eps - C^-1 sigma, flow = sbar of the
   stress recomputed from them), so re-evaluating it is elastic, bit for bit. */
inline double j2_return(double E, double nu, const Plasticity &pl, double ex, double ey,
                        double *state, double &sy_out)
{
  const double c = E / (1.0 - nu * nu);
  double sx = c * ((ex - state[J2_EPX]) + nu * (ey - state[J2_EPY]));
  double sy = c * ((ey - state[J2_EPY]) + nu * (ex - state[J2_EPX]));
  const double current = state[J2_FLOW] > 0.0 ? state[J2_FLOW] : pl.sigma_y;
  const double sbar_trial = std::sqrt(sx * sx - sx * sy + sy * sy);
  if (sbar_trial <= current * (1.0 + YIELD_TOLERANCE)) {
    sy_out = sy;
    return sx;
  }
  const double rt = 0.7071067811865476;    // 1/sqrt2
  const double sp = (sx + sy) * rt, sm = (sx - sy) * rt;
  const double ap = E / (3.0 * (1.0 - nu)), am = E / (1.0 + nu);
  const double alpha0 = state[J2_ALPHA];
  // sbar, its derivative, and the flow stress with its slope, at dgamma
  auto residual = [&](double g, double &dres, double &sbar) {
    const double fp = 1.0 / (1.0 + g * ap), fm = 1.0 / (1.0 + g * am);
    const double a = sp * fp, b = sm * fm;
    sbar = std::sqrt(0.5 * a * a + 1.5 * b * b);
    // d sbar / d g = -(a^2 ap fp / 2 + 3 b^2 am fm / 2) / sbar
    const double dsbar = -(0.5 * a * a * ap * fp + 1.5 * b * b * am * fm) / sbar;
    const double alpha = alpha0 + (2.0 / 3.0) * g * sbar;
    double hard = 0.0, slope = 0.0;
    if (pl.K > 0.0 && alpha > 0.0) {
      hard = pl.K * std::pow(alpha, pl.n);
      slope = pl.n * hard / alpha;
    }
    dres = dsbar - slope * (2.0 / 3.0) * (sbar + g * dsbar);
    return sbar - pl.sigma_y - hard;
  };
  double lo = 0.0, hi = (sbar_trial / pl.sigma_y - 1.0) / std::min(ap, am);
  // first guess from the linearised uniaxial return: d alpha ~ (sbar_trial - flow) / (E + H)
  const double H = (alpha0 > 0.0 && state[J2_FLOW] > pl.sigma_y)
      ? pl.n * (state[J2_FLOW] - pl.sigma_y) / alpha0 : 0.0;
  double g = 1.5 * (sbar_trial - current) / ((E + H) * current);
  if (!(g > lo && g < hi)) g = 0.5 * (lo + hi);
  double sbar = sbar_trial;
  for (int it = 0; it < 100; it++) {
    double dres;
    const double res = residual(g, dres, sbar);
    if (std::fabs(res) <= 1e-14 * sbar) break;
    if (res > 0.0) lo = g;
    else hi = g;
    double next = g - res / dres;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo <= 1e-17 * hi) break;
    g = next;
  }
  {
    double dres;
    residual(g, dres, sbar);    // sbar at the final dgamma
  }
  const double fp = 1.0 / (1.0 + g * ap), fm = 1.0 / (1.0 + g * am);
  const double rsx = (sp * fp + sm * fm) * rt, rsy = (sp * fp - sm * fm) * rt;
  // plastic strains eps - C^-1 sigma; then the stress of the elastic law's expression
  state[J2_EPX] = ex - (rsx - nu * rsy) / E;
  state[J2_EPY] = ey - (rsy - nu * rsx) / E;
  state[J2_ALPHA] = alpha0 + (2.0 / 3.0) * g * sbar;
  sx = c * ((ex - state[J2_EPX]) + nu * (ey - state[J2_EPY]));
  sy = c * ((ey - state[J2_EPY]) + nu * (ex - state[J2_EPX]));
  state[J2_FLOW] = std::sqrt(sx * sx - sx * sy + sy * sy);
  sy_out = sy;
  return sx;
}

/* J2 law of a link: at each point z through the thickness the link's own nominal
   strain ex = (u_n + z theta_b)/d0 and the transverse one ey = eps_y + z kappa_y (means
   of the transverse links, fix dem/shell/poisson: their real strain and curvature, no
   plane-stress equivalents) give, in true strain, the J2 point's sx; N and M integrate
   the nominal sx / (1 + ex) over the initial section, as the LUDWIK law. Without
   transverse links (`transverse` false) each point is the 1-D LUDWIK fibre. */
inline Resultants j2_law(const LawSection &sec, const Plasticity &pl, double inv_d0,
                         double stretch, double theta, bool transverse, double eps_y,
                         double kappa_y, double *hist)
{
  double normal = 0.0, moment = 0.0;
  double *layer = hist + H_LAYERS;
  for (int k = 0; k < pl.nlayer; k++) {
    const double z = pl.fibre_z[k] * sec.h;
    const double ex = std::max((stretch + z * theta) * inv_d0, CRUSH_STRAIN);
    double sigma_true;
    if (transverse) {
      const double ey = std::max(eps_y + z * kappa_y, CRUSH_STRAIN);
      double sy;
      sigma_true = j2_return(sec.E, sec.nu, pl, std::log1p(ex), std::log1p(ey),
                             layer + J2_STRIDE * k, sy);
    } else {
      sigma_true = ludwik_return_general(sec.E, pl, std::log1p(ex), layer + J2_STRIDE * k);
    }
    const double sigma = sigma_true / (1.0 + ex);
    normal += pl.weight[k] * sigma;
    moment += pl.weight[k] * sigma * z;
  }
  Resultants res;
  res.normal = normal * sec.area;
  res.moment = moment * sec.area;
  res.energy = 0.5 * (res.normal * res.normal * sec.inv_EA + res.moment * res.moment * sec.inv_EIb) / inv_d0;
  return res;
}

/* Elastic tangent of the Ludwik section about its state: each fibre's nominal stress
   sigma~ / (1 + eps) with sigma~ = E (ln(1 + eps) - eps_p) has the slope
   (E - sigma~) / (1 + eps)^2, which grows as the fibre shortens (about 4 E at
   CRUSH_STRAIN, where the slope is taken for fibres crushed beyond it: they stiffen
   again as soon as they lengthen). k = dN/du, dN/dtheta = dM/du, dM/dtheta. Each fibre's
   plastic strain is at hist[H_LAYERS + stride l + plastic_strain] (J2 points: their
   strain along the link; their transverse strain's share of the stress is left out). */
inline void ludwik_tangent(const LawSection &sec, const Plasticity &pl, double d0,
                           double stretch, double theta, const double *hist, double k[3],
                           int stride = 2, int plastic_strain = 0)
{
  const double *layer = hist + H_LAYERS + plastic_strain;
  double k0 = 0.0, k1 = 0.0, k2 = 0.0;
  for (int l = 0; l < pl.nlayer; l++) {
    const double z = pl.fibre_z[l] * sec.h;
    const double eps = std::max((stretch + z * theta) / d0, CRUSH_STRAIN);
    const double sigma_true = sec.E * (std::log1p(eps) - layer[stride * l]);
    const double slope = pl.weight[l] * std::max(sec.E - sigma_true, 0.0) / ((1.0 + eps) * (1.0 + eps));
    k0 += slope;
    k1 += slope * z;
    k2 += slope * z * z;
  }
  const double scale = sec.area / d0;
  k[0] = k0 * scale;
  k[1] = k1 * scale;
  k[2] = k2 * scale;
}

}    // namespace DEMShell

#endif
