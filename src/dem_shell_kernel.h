/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Stateless physics of one dem/shell bond (Goto, Arai, Nagata, eqs. 1-8):
   co-rotational kinematics in the bond's mid frame, elastic springs, dashpots.

   Frames. At bond creation the bond frame E0 = [e1 e2 e3] (e1 along the bond, e3 the
   averaged shell normal made orthogonal to e1, e2 = e3 x e1) is stored in each
   particle's body frame as p = conj(q0) * E0. The frame carried by particle a is then
   Fa = qa * pa, by b Fb = qb * pb; the relative rotation Qr = conj(Fa) * Fb gives the
   rotation vector theta (twist about e1, out-of-plane bending about e2, in-plane bending
   about e3) and the mid frame Fm = Fa * sqrt(Qr). The bond vector in Fm gives stretch
   and the two shear displacements. All of it is invariant under rigid motion.

   Energy   U = kn/2 (|r|-d0-e th3)^2 + ks/2 (s2^2 + s3^2) + (kt th1^2 + kb th2^2 + ki th3^2)/2
            (e: the strip's centroid along e2, 0 unless the strip lies off the link)
   Forces   -dU/dx exactly; shear moment r x F split equally between the particles, so
            that every bond balances force and moment to round-off.
------------------------------------------------------------------------- */

#ifndef DEMSHELL_KERNEL_H
#define DEMSHELL_KERNEL_H

#include "dem_shell_material.h"
#include "dem_shell_math.h"
#include "dem_shell_twist_fibres.h"

namespace DEMShell {

// Per bond type section constants; a bond's stiffness is constant / d0.
struct Section {
  LawSection law;    // what the plastic laws need
  double nu;         // Poisson ratio
  double plane_stress; // 1 / (1 - nu^2)
  double EA;      // E db h            -> kn = EA / d0                     (eq. 2)
  double GA2;     // 2 G db h          -> ks = GA2 / d0                    (eq. 2)
  double GJ;      // G db h^3 / 6      -> kt = GJ / d0                     (eq. 4)
  double EIb;     // E db h^3 / 12     -> kb = EIb / d0, out of plane      (eq. 4)
  double EIi;     // E h db^3 / 12     -> ki = EIi / d0, in-plane bending
  double offset;  // centroid of the link's strip along e2 (0: the strip is centred on the
                  // link; a free edge's half strip lies to one side), see bond_strains
  double damping_ratio;    // ratio of critical damping of each spring (eqs. 7-8), 0 = none
};

// Per-bond reference stored in the history: d0, then pa and pb (4 each).
enum { REF_D0 = 0, REF_PA = 1, REF_PB = 5, NREF = 9 };

// The work a plastic bond has dissipated, read from its history after an evaluation: the
// work done on its law's springs less the elastic energy they store at the resultants
// that evaluation recorded (its Resultants::energy)
template <class Law>
double dissipated_work(const LawSection &sec, const Plasticity &pl, const double *hist)
{
  static_assert(Law::plastic, "only a plastic law dissipates work");
  const double normal = hist[H_LAST_N], moment = hist[H_LAST_M];
  double twice_stored = normal * normal * sec.inv_EA + moment * moment * sec.inv_EIb;
  if (Law::inplane_fibres && pl.nwidth > 1) {
    const double inplane = hist[inplane_slot(pl) + IN_LAST_M];
    twice_stored += inplane * inplane / sec.EIi;
  }
  const double twist = pl.twist_plastic ? hist[twist_slot(pl) + TW_ENERGY] : 0.0;
  return hist[H_WORK] - 0.5 * hist[REF_D0] * twice_stored - twist;
}

// What a particle contributes to the dashpots.
struct Motion {
  const double *v, *omega;
  double mass, inertia;
};

// Rotary inertia of a particle, I = SPHERE_INERTIA m r^2, as fix nve/bpm/sphere (a solid
// sphere's) and fix nve/dem/shell integrate it.
constexpr double SPHERE_INERTIA = 0.4;
inline double sphere_inertia(double mass, double radius)
{
  return SPHERE_INERTIA * mass * radius * radius;
}

// Deformation measures and resultants of one bond, for single() and diagnostics.
struct BondState {
  double stretch;      // |r| - d0 - e th3, the stretch of the strip's centroid
  double shear[2];     // transverse displacements along e2, e3 of the mid frame
  double rot[3];       // twist, out-of-plane bending, in-plane bending (rad)
  double fn;           // normal force, positive in tension
  double moment[3];    // twist and bending moments in the mid frame
};

// Rigid bond frame from the current geometry; returns false when it is degenerate.
inline bool reference_frame(const double *r, const double *na, const double *nb, double *frame_q)
{
  const double len = norm3(r);
  if (!(len > 0.0)) return false;
  double e1[3] = {r[0] / len, r[1] / len, r[2] / len};
  double n[3] = {na[0] + nb[0], na[1] + nb[1], na[2] + nb[2]};
  const double nn = dot3(n, e1);
  double e3[3] = {n[0] - nn * e1[0], n[1] - nn * e1[1], n[2] - nn * e1[2]};
  const double l3 = norm3(e3);
  // the averaged normal must keep a component normal to the bond
  if (!(l3 > 1.0e-6 * norm3(n))) return false;
  e3[0] /= l3;
  e3[1] /= l3;
  e3[2] /= l3;
  double e2[3];
  cross3(e3, e1, e2);
  frame_to_quat(e1, e2, e3, frame_q);
  return true;
}

// Reference of a new bond: d0 and the bond frame in each particle's body frame.
inline void make_reference(double d0, const double *frame_q, const double *qa, const double *qb,
                           double *ref)
{
  ref[REF_D0] = d0;
  qconjmul(qa, frame_q, ref + REF_PA);
  qconjmul(qb, frame_q, ref + REF_PB);
}

// Co-rotational deformation of one bond (T = double, M = bool) or of a block of bonds,
// a lane each (Vec4, Mask4): mid frame, rotation vector, bond vector.
template <class T, class M> struct KinematicsT {
  T R[3][3];       // mid frame, columns e1m e2m e3m in space
  T th[3];         // twist, out-of-plane bending, in-plane bending
  T rl[3];         // bond vector in the mid frame
  T len;           // |r|
  T arc;           // (|theta|/2) / sin(|theta|/2), for the exact spring torques
  T excess;        // (arc - 1) / |theta|^2, the same
  T tan4[3];       // tan(|theta|/4) theta/|theta|, for the exact shear torques
  M overturned;    // |theta| > 4 pi / 3: no longer a bond (see bond_rotation)
};
using Kinematics = KinematicsT<double, bool>;

// The frame particle a carries, Fa = qa pa, the relative rotation qr = conj(Fa) Fb, and
// the rotation vector's scalars (see bond_kinematics); of one bond or a block.
template <class T> struct BondRotationT {
  T fa[4], qr[4];
  T inv;       // 1 / (1 + w)
  T ratio;     // atan(|t|) / |t| of the quarter-angle vector t = v / (1 + w)
  T excess;    // (arc - 1) / |theta|^2
};
using BondRotation = BondRotationT<double>;

template <class T>
DEMSHELL_INLINE void bond_rotation(const T *__restrict pa, const T *__restrict pb,
                                   const T *__restrict qa, const T *__restrict qb,
                                   BondRotationT<T> &__restrict rot)
{
  T fb_q[4];
  qmul(qa, pa, rot.fa);
  qmul(qb, pb, fb_q);
  qconjmul(rot.fa, fb_q, rot.qr);
  /* qr is the identity when the bond is made and moves continuously with the particles'
     quaternions, which integrators never negate. It is taken as it is: turned to the
     shortest rotation (w >= 0) it would jump to the other side at |theta| = pi and turn
     the mid frame by half a turn, changing the shear at a stroke. Beyond
     |theta| = 4 pi / 3 (w < -1/2) the bond counts as overturned (it breaks, or the run
     stops), well before the rotation vector's singularity at 2 pi (w = -1).
     Quarter-angle form: t = v / (1 + w) = tan(|theta|/4) n, regular for w > -1;
     theta = 4 atan(|t|)/|t| t, and |v| = sin(|theta|/2) gives arc = theta / (2 |v|). */
  rot.inv = 1.0 / (1.0 + rot.qr[0]);
  const T t4[3] = {rot.qr[1] * rot.inv, rot.qr[2] * rot.inv, rot.qr[3] * rot.inv};
  const T x = dot3(t4, t4);
  // |theta|^2 = 16 x ratio^2
  quarter_angle_series(x, 16.0 * x, rot.ratio, rot.excess);
}

template <class T, class M>
DEMSHELL_INLINE void bond_kinematics(const BondRotationT<T> &__restrict rot,
                                     const T *__restrict r, KinematicsT<T, M> &__restrict k)
{
  const T w = rot.qr[0], inv = rot.inv;
  const T v[3] = {rot.qr[1], rot.qr[2], rot.qr[3]};
  k.overturned = w < -0.5;
  for (int c = 0; c < 3; ++c) k.tan4[c] = v[c] * inv;
  k.excess = rot.excess;
  const T factor = 4.0 * inv * rot.ratio;
  for (int c = 0; c < 3; ++c) k.th[c] = factor * v[c];
  k.arc = 0.5 * factor;

  /* mid frame Fa sqrt(qr), sqrt(qr) = (1 + qr) / |1 + qr|: the matrix of the unnormalised
     p = Fa (1 + qr) is |p|^2 = 2 (1 + w) times the rotation, so no square root is needed */
  const T one_plus[4] = {1.0 + w, v[0], v[1], v[2]};
  T p[4];
  qmul(rot.fa, one_plus, p);
  quat_to_mat(p, k.R);
  const T scale = 0.5 * inv;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) k.R[a][c] *= scale;

  for (int c = 0; c < 3; ++c) k.rl[c] = k.R[0][c] * r[0] + k.R[1][c] * r[1] + k.R[2][c] * r[2];
  k.len = norm3(r);
}

DEMSHELL_INLINE void bond_kinematics(const double *__restrict ref, const double *__restrict r,
                                     const double *__restrict qa, const double *__restrict qb,
                                     Kinematics &__restrict k)
{
  BondRotation rot;
  bond_rotation(ref + REF_PA, ref + REF_PB, qa, qb, rot);
  bond_kinematics(rot, r, k);
}

// Poisson coupling (fix dem/shell/poisson): mean strain and curvature of the links
// transverse to this one at its two atoms.
struct Transverse {
  double eps, kappa;
  bool present;
};

// A bond's strain measures for the law of its normal and bending springs (bond_strains).
struct SpringStrains {
  double d0, inv_d0, stretch;    // reference length, its inverse, the centroid's stretch
  double u, theta;               // the springs' stretch and bending rotation
  bool inplane_law;              // the law's fibres take the in-plane bending too
};

// the stretch of a bond's strip at its centroid from the link's stretch |r| - d0 and its
// in-plane bending th3 (of one bond or a block)
template <class T> DEMSHELL_INLINE T centroid_stretch(const Section &sec, T link_stretch, T th3)
{
  return link_stretch - sec.offset * th3;
}

/* The first part of bond_response: the strain measures of the normal and bending
   springs, the largest fibre strain (plastic laws) and the fracture test. Returns true
   when the bond breaks: then fb, ta, tb are zero and `taken` is the energy it takes
   away. Split from the rest (bond_forces) so that the laws of several bonds can be
   evaluated together between the two (dem_shell_ludwik_lanes.h). */
template <class Law, bool POISSON>
DEMSHELL_INLINE bool bond_strains(const Section &sec, const Plasticity &pl, double *ref,
                                  const Kinematics &kin, const Transverse *tr,
                                  SpringStrains &s, double *fb, double *ta, double *tb,
                                  double &taken)
{
  const double d0 = ref[REF_D0];
  const double inv_d0 = 1.0 / d0;
  const double *th = kin.th;
  const double rl2 = kin.rl[1], rl3 = kin.rl[2];
  /* the stretch of the strip's centroid line: a fibre at y along e2 stretches by
     |r| - d0 - y th3 (in-plane bending), so a strip whose centroid lies at e off the link
     (the half strip of a free edge) couples its normal force to the in-plane bending, and
     its lattice section gets the strip's own first and second moments about the link */
  const double stretch = centroid_stretch(sec, kin.len - d0, th[2]);
  s.d0 = d0;
  s.inv_d0 = inv_d0;
  s.stretch = stretch;

  // the law's fibres take the in-plane bending too (plastic ludwik width_layers M > 1)
  bool inplane_law = false;
  if constexpr (Law::inplane_fibres) inplane_law = pl.nwidth > 1;
  s.inplane_law = inplane_law;

  // the most stretched fibre: plastic laws record the largest reached, fracture tests it
  if (Law::plastic || pl.eps_f > 0.0) {
    const double fibre = (stretch + std::fabs(th[1]) * 0.5 * sec.law.h +
                          (inplane_law ? std::fabs(th[2]) * 0.5 * sec.law.width : 0.0)) * inv_d0;
    if (Law::plastic && fibre > ref[H_MAXSTRAIN]) ref[H_MAXSTRAIN] = fibre;
    if (pl.eps_f > 0.0 && (fibre >= pl.eps_f || kin.overturned)) {
      const double kn = sec.EA * inv_d0, ks = sec.GA2 * inv_d0;
      const double kt = sec.GJ * inv_d0, kb = sec.EIb * inv_d0, ki = sec.EIi * inv_d0;
      for (int k = 0; k < 3; ++k) fb[k] = ta[k] = tb[k] = 0.0;
      // what the bond takes with it: its elastic springs' energy, and the work done on
      // its law's springs (their energy when elastic)
      const double others = 0.5 * (ks * (rl2 * rl2 + rl3 * rl3) +
                                   (pl.twist_plastic ? 0.0 : kt * th[0] * th[0]) +
                                   (inplane_law ? 0.0 : ki * th[2] * th[2]));
      taken = others + (!Law::plastic ? 0.5 * (kn * stretch * stretch + kb * th[1] * th[1])
                                      : ref[H_WORK]);
      return true;
    }
  }

  // the springs' stretch and bending rotation; with Poisson coupling the plane-stress
  // equivalents, so that E times them is the plate's stress (elastic-based in plasticity)
  double u = stretch, theta = th[1];
  if (POISSON && Law::plane_stress_springs && tr->present) {
    u = sec.plane_stress * (stretch + sec.nu * tr->eps * d0);
    theta = sec.plane_stress * (th[1] + sec.nu * tr->kappa * d0);
  }
  s.u = u;
  s.theta = theta;
  return false;
}

// A plastic law's resultants of one bond from its strain measures (updates its state).
template <class Law, bool POISSON>
DEMSHELL_INLINE Resultants law_resultants(const Section &sec, const Plasticity &pl, double *ref,
                                          const Kinematics &kin, const Transverse *tr,
                                          const SpringStrains &s)
{
  if constexpr (Law::inplane_fibres) {
    if (s.inplane_law)
      return Law::respond_inplane(sec.law, pl, s.d0, s.inv_d0, s.u, s.theta, kin.th[2], ref);
  }
  return Law::respond(sec.law, pl, s.d0, s.inv_d0, sec.EIb * s.inv_d0, s.u, s.theta,
                      POISSON ? tr : nullptr, ref);
}

/* The rest of bond_response: from the strain measures and (plastic laws) the law's
   resultants `res`, the forces and torques, the work and last state of a plastic law;
   returns the energy (see bond_response). */
template <class Law, bool DAMP, bool STATE, bool ENERGY>
DEMSHELL_INLINE double bond_forces(const Section &sec, const Plasticity &pl, double *ref,
                                   const Kinematics &kin, const double *r,
                                   const SpringStrains &s, const Resultants &res,
                                   const Motion *ma, const Motion *mb, double *fb, double *ta,
                                   double *tb, BondState *state)
{
  const double inv_d0 = s.inv_d0;
  const double(&R)[3][3] = kin.R;
  const double *th = kin.th;
  const double rl2 = kin.rl[1], rl3 = kin.rl[2];
  const double len = kin.len;
  const double stretch = s.stretch, u = s.u, theta = s.theta;
  const bool inplane_law = s.inplane_law;
  const double kn = sec.EA * inv_d0, ks = sec.GA2 * inv_d0;
  const double kt = sec.GJ * inv_d0, kb = sec.EIb * inv_d0, ki = sec.EIi * inv_d0;

  // resultants in the mid frame: force on b along e1 (normal) and e2, e3 (shear)
  double fn, m2, energy, m3 = ki * th[2];
  if constexpr (!Law::plastic) {
    fn = -kn * u;
    m2 = kb * theta;
    // 1/2 (force x stretch + moment x rotation) sums to the plate's strain energy
    energy = ENERGY ? 0.5 * (kn * u * stretch + kb * theta * th[1]) : 0.0;
  } else {
    fn = -res.normal;
    m2 = res.moment;
    energy = res.energy;
    // the springs' work on the real stretch and rotation, trapezoidal between evaluations
    ref[H_WORK] += 0.5 * (ref[H_LAST_N] + res.normal) * (stretch - ref[H_LAST_U]) +
        0.5 * (ref[H_LAST_M] + res.moment) * (th[1] - ref[H_LAST_THETA]);
    if (inplane_law) {
      double *last = ref + inplane_slot(pl);
      ref[H_WORK] += 0.5 * (last[IN_LAST_M] + res.inplane) * (th[2] - last[IN_LAST_THETA]);
      last[IN_LAST_M] = res.inplane;
      last[IN_LAST_THETA] = th[2];
      m3 = res.inplane;
    }
    ref[H_LAST_N] = res.normal;
    ref[H_LAST_M] = res.moment;
    ref[H_LAST_U] = stretch;
    ref[H_LAST_THETA] = th[1];
  }
  // the normal force acts on the strip's centroid: its moment -e N about e3 (fn = -N)
  m3 += sec.offset * fn;
  double fl2 = -ks * rl2, fl3 = -ks * rl3;
  double m1 = kt * th[0];
  bool twist_law = false;
  if constexpr (Law::plastic) {
    if (pl.twist_plastic) {
      twist_law = true;
      double *tw = ref + twist_slot(pl);
      const TwistResponse twist = twist_fibres(sec.law, pl, s.d0, inv_d0, th[0], tw);
      ref[H_WORK] += 0.5 * (tw[TW_LAST_M] + twist.moment) * (th[0] - tw[TW_LAST_THETA]);
      tw[TW_LAST_M] = twist.moment;
      tw[TW_LAST_THETA] = th[0];
      tw[TW_ENERGY] = twist.energy;
      m1 = twist.moment;
      energy += twist.energy;
    }
  }
  if (ENERGY || Law::plastic)
    energy += 0.5 * (ks * (rl2 * rl2 + rl3 * rl3) + (twist_law ? 0.0 : kt * th[0] * th[0]) +
                     (inplane_law ? 0.0 : ki * th[2] * th[2]));

  // normal force acts along r, not along e1 of the mid frame
  const double inv_len = 1.0 / len;
  double fbv[3];
  for (int k = 0; k < 3; ++k) fbv[k] = fn * r[k] * inv_len;

  if (DAMP) {
    const double mred = ma->mass * mb->mass / (ma->mass + mb->mass);
    const double ired = ma->inertia * mb->inertia / (ma->inertia + mb->inertia);
    const double two_zeta = 2.0 * sec.damping_ratio;
    double vrel[3], wavg[3], wrel[3];
    for (int k = 0; k < 3; ++k) {
      vrel[k] = mb->v[k] - ma->v[k];
      wavg[k] = 0.5 * (ma->omega[k] + mb->omega[k]);
      wrel[k] = mb->omega[k] - ma->omega[k];
    }
    // relative velocity less the part of a rigid rotation with the mean spin
    double wxr[3];
    cross3(wavg, r, wxr);
    for (int k = 0; k < 3; ++k) vrel[k] -= wxr[k];
    const double vn = (vrel[0] * r[0] + vrel[1] * r[1] + vrel[2] * r[2]) * inv_len;
    const double v2 = R[0][1] * vrel[0] + R[1][1] * vrel[1] + R[2][1] * vrel[2];
    const double v3 = R[0][2] * vrel[0] + R[1][2] * vrel[1] + R[2][2] * vrel[2];
    const double w1 = R[0][0] * wrel[0] + R[1][0] * wrel[1] + R[2][0] * wrel[2];
    const double w2 = R[0][1] * wrel[0] + R[1][1] * wrel[1] + R[2][1] * wrel[2];
    const double w3 = R[0][2] * wrel[0] + R[1][2] * wrel[1] + R[2][2] * wrel[2];
    const double cn = two_zeta * std::sqrt(kn * mred), cs = two_zeta * std::sqrt(ks * mred);
    const double dn = cn * vn;
    for (int k = 0; k < 3; ++k) fbv[k] -= dn * r[k] * inv_len;
    fl2 -= cs * v2;
    fl3 -= cs * v3;
    m1 += two_zeta * std::sqrt(kt * ired) * w1;
    m2 += two_zeta * std::sqrt(kb * ired) * w2;
    m3 += two_zeta * std::sqrt(ki * ired) * w3;
    fn -= dn;
  }

  if (STATE) {
    state->moment[0] = m1;
    state->moment[1] = m2;
    state->moment[2] = m3;
  }

  /* the moments m are conjugate to theta; the torques that are their exact gradient
     with respect to the particles' rotations are, in the mid frame, m along theta and
     arc = (|theta|/2)/sin(|theta|/2) times m across it (inverse Jacobian of the
     rotation-vector map, which with the mid frame has no skew part) */
  {
    const double g = kin.excess;
    const double tm = g * (th[0] * m1 + th[1] * m2 + th[2] * m3);
    m1 = kin.arc * m1 - tm * th[0];
    m2 = kin.arc * m2 - tm * th[1];
    m3 = kin.arc * m3 - tm * th[2];
  }

  /* shear: the couple tau = -rl x f of the shear force turns the mid frame; its exact
     share on each particle is (tau -+ tan(|theta|/4) n x tau)/2 (a, b), which sums to
     tau, so force and moment balance stay exact */
  const double tau[3] = {-(rl2 * fl3 - kin.rl[2] * fl2), kin.rl[0] * fl3, -kin.rl[0] * fl2};
  const double *c4 = kin.tan4;
  const double skew[3] = {c4[1] * tau[2] - c4[2] * tau[1], c4[2] * tau[0] - c4[0] * tau[2],
                          c4[0] * tau[1] - c4[1] * tau[0]};
  double la[3], lb[3];
  la[0] = m1 + 0.5 * (tau[0] - skew[0]);
  la[1] = m2 + 0.5 * (tau[1] - skew[1]);
  la[2] = m3 + 0.5 * (tau[2] - skew[2]);
  lb[0] = -m1 + 0.5 * (tau[0] + skew[0]);
  lb[1] = -m2 + 0.5 * (tau[1] + skew[1]);
  lb[2] = -m3 + 0.5 * (tau[2] + skew[2]);

  // forces and torques to the space frame
  for (int k = 0; k < 3; ++k) {
    fb[k] = fbv[k] + R[k][1] * fl2 + R[k][2] * fl3;
    ta[k] = R[k][0] * la[0] + R[k][1] * la[1] + R[k][2] * la[2];
    tb[k] = R[k][0] * lb[0] + R[k][1] * lb[1] + R[k][2] * lb[2];
  }

  if (STATE) {
    state->stretch = stretch;
    state->shear[0] = rl2;
    state->shear[1] = rl3;
    state->rot[0] = th[0];
    state->rot[1] = th[1];
    state->rot[2] = th[2];
    state->fn = -fn;
  }
  return energy;
}

/* Forces and torques of one bond on particles a and b (a = lower tag) from its
   kinematics. r = xb - xa. Writes fb (force on b; a gets -fb), ta, tb; returns the
   energy. Law is the material law of the normal and bending springs (an entry of
   dem_shell_laws.h; a plastic one updates its history in ref); DAMP adds the dashpots; STATE fills *state; POISSON
   couples the normal and bending springs to the transverse links (plane stress,
   sigma_x = E/(1-nu^2) (eps_x + nu eps_y), m_x = D (kappa_x + nu kappa_y)). A bond whose
   fibre strain reaches the fracture strain, or that is overturned, sets broken (if its
   type may break), exerts nothing and returns the energy it takes away. Without ENERGY
   an elastic bond that does not break returns 0 (its energy is not needed). */
template <class Law, bool DAMP, bool STATE, bool POISSON, bool ENERGY = true>
DEMSHELL_INLINE double bond_response(const Section &sec, const Plasticity &pl, double *ref,
                            const Kinematics &kin, const double *r, const Transverse *tr,
                            const Motion *ma, const Motion *mb, double *fb, double *ta,
                            double *tb, BondState *state, bool &broken)
{
  SpringStrains s;
  double taken;
  if (bond_strains<Law, POISSON>(sec, pl, ref, kin, tr, s, fb, ta, tb, taken)) {
    broken = true;
    return taken;
  }
  Resultants res{};
  if constexpr (Law::plastic) res = law_resultants<Law, POISSON>(sec, pl, ref, kin, tr, s);
  return bond_forces<Law, DAMP, STATE, ENERGY>(sec, pl, ref, kin, r, s, res, ma, mb, fb, ta,
                                               tb, state);
}

// Kinematics and response of one bond without Poisson coupling.
template <class Law, bool DAMP, bool STATE>
inline double bond_kernel(const Section &sec, const Plasticity &pl, double *ref,
                          const double *r, const double *qa, const double *qb,
                          const Motion *ma, const Motion *mb, double *fb, double *ta,
                          double *tb, BondState *state, bool &broken)
{
  Kinematics kin;
  bond_kinematics(ref, r, qa, qb, kin);
  return bond_response<Law, DAMP, STATE, false>(sec, pl, ref, kin, r, nullptr, ma, mb, fb, ta,
                                                tb, state, broken);
}

}    // namespace DEMShell

#endif
