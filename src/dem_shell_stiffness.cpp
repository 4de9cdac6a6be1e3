/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The linearised stiffness of the lattice, see dem_shell_stiffness.h.
------------------------------------------------------------------------- */

#include "dem_shell_stiffness.h"

#include "atom.h"
#include "comm.h"
#include "dem_shell_laws.h"
#include "dem_shell_tangent.h"
#include "lammps.h"
#include "memory.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;

namespace DEMShell {
namespace {

// columns of the mid frame: c-th basis vector, component k = R[k][c]
inline double column_dot(const Kinematics &k, int c, const double *x)
{
  return k.R[0][c] * x[0] + k.R[1][c] * x[1] + k.R[2][c] * x[2];
}

// the inverse Jacobian of the rotation vector (symmetric in the mid frame): arc across
// theta, 1 along it; the kernel maps the spring moments to torques with it
inline void inverse_jacobian(const Kinematics &k, const double *in, double *out)
{
  const double along = k.excess * (k.th[0] * in[0] + k.th[1] * in[1] + k.th[2] * in[2]);
  for (int c = 0; c < 3; c++) out[c] = k.arc * in[c] - along * k.th[c];
}

// tan(|theta|/4) theta/|theta| in space: the mid frame turns with the particles' mean
// rotation plus half the relative one crossed with it (exact at any |theta|, see the
// shear torques of bond_forces)
inline void mid_frame_skew(const Kinematics &k, double *c)
{
  for (int a = 0; a < 3; a++) c[a] = k.R[a][0] * k.tan4[0] + k.R[a][1] * k.tan4[1] + k.R[a][2] * k.tan4[2];
}

/* a bond's deformation increments for particle increments (ua, wa), (ub, wb): stretch
   along r, shear along e2, e3 of the mid frame (which turns by (wa + wb)/2 +
   (wb - wa) x c/2, c = tan(|theta|/4) n: the mean rotation when theta is small), twist,
   bending, in-plane bending */
inline void increments(const Kinematics &k, const double *r, const double *ua,
                       const double *wa, const double *ub, const double *wb, double *q)
{
  double du[3], dpsi[3], c[3], skew[3], wm[3];
  for (int i = 0; i < 3; i++) {
    du[i] = ub[i] - ua[i];
    dpsi[i] = wb[i] - wa[i];
  }
  mid_frame_skew(k, c);
  cross3(dpsi, c, skew);
  for (int i = 0; i < 3; i++) wm[i] = 0.5 * (wa[i] + wb[i] + skew[i]);
  q[0] = dot3(r, du) / k.len;
  double wxr[3];
  cross3(wm, r, wxr);
  const double d[3] = {du[0] - wxr[0], du[1] - wxr[1], du[2] - wxr[2]};
  q[1] = column_dot(k, 1, d);
  q[2] = column_dot(k, 2, d);
  const double psi[3] = {column_dot(k, 0, dpsi), column_dot(k, 1, dpsi), column_dot(k, 2, dpsi)};
  inverse_jacobian(k, psi, q + 3);
}

// the transpose of increments(): generalized forces g (normal, two shear, three moments)
// to forces and torques on a and b
inline void scatter(const Kinematics &k, const double *r, const double *g, double *fa,
                    double *ta, double *fb, double *tb)
{
  double m[3];
  inverse_jacobian(k, g + 3, m);
  const double inv_len = 1.0 / k.len;
  double fs[3], tau[3];
  for (int c = 0; c < 3; c++) {
    fs[c] = g[1] * k.R[c][1] + g[2] * k.R[c][2];
    tau[c] = m[0] * k.R[c][0] + m[1] * k.R[c][1] + m[2] * k.R[c][2];
  }
  // the shear couple, shared as bond_forces does: (lever -+ c x lever)/2
  double lever[3], c4[3], skew[3];
  cross3(fs, r, lever);
  mid_frame_skew(k, c4);
  cross3(c4, lever, skew);
  for (int c = 0; c < 3; c++) {
    const double f = g[0] * r[c] * inv_len + fs[c];
    fa[c] = -f;
    fb[c] = f;
    ta[c] = 0.5 * (lever[c] - skew[c]) - tau[c];
    tb[c] = 0.5 * (lever[c] + skew[c]) + tau[c];
  }
}

// the stretch increment q[0] of the link to its strip's centroid (bond_strains); the
// normal force g[0] then adds its moment -e g[0] about e3 (the transposed map)
inline void to_centroid(const Section &sec, double q[6])
{
  q[0] -= sec.offset * q[5];
}

// symmetric tensor s (xx yy zz xy xz yz) += x t t^T
inline void add_dyad(double *s, double x, const double *t)
{
  s[0] += x * t[0] * t[0];
  s[1] += x * t[1] * t[1];
  s[2] += x * t[2] * t[2];
  s[3] += x * t[0] * t[1];
  s[4] += x * t[0] * t[2];
  s[5] += x * t[1] * t[2];
}

// (I - t t^T) : (sa + sb): the sum over the links of a and b weighted by sin^2 of their
// angle to t, as the Poisson coupling weights them
inline double transverse(const double *t, const double *sa, const double *sb)
{
  double s[6];
  for (int c = 0; c < 6; c++) s[c] = sa[c] + sb[c];
  return tangent_weighted(t, s, s + 3);
}

// (I - t t^T) : s, one atom's sums s weighted as the tangent weights do
inline double transverse_one(const double *t, const double *s)
{
  return tangent_weighted(t, s, s + 3);
}

// the unit vector from atom a to atom b
inline void unit_bond_vector(double **x, int a, int b, double *t)
{
  const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
  const double len = norm3(r);
  for (int k = 0; k < 3; k++) t[k] = r[k] / len;
}

// column c of the frame of quaternion q
inline void frame_column(const double *q, int c, double *out)
{
  double R[3][3];
  quat_to_mat(q, R);
  for (int k = 0; k < 3; k++) out[k] = R[k][c];
}

// the Poisson coupling's threshold: a link without transverse links is uniaxial
constexpr double PRESENT = 1e-6;

}    // namespace

/* ---------------------------------------------------------------------- */

StiffnessOperator::StiffnessOperator(LAMMPS *_lmp, const StiffnessInputs &inputs,
                                     FirstPass &first_pass, std::vector<ContactBlock> blocks) :
    lmp(_lmp), in(inputs), ring(first_pass), contacts(std::move(blocks)), tangents_vary(false)
{
  Atom *atom = lmp->atom;
  nlocal = atom->nlocal;
  nall = atom->nlocal + atom->nghost;
  scale_t.resize(nall);
  scale_r.resize(nall);
  for (int i = 0; i < nall; i++) {
    const double m = atom->rmass[i], inertia = sphere_inertia(m, atom->radius[i]);
    scale_t[i] = m > 0.0 ? 1.0 / std::sqrt(m) : 0.0;
    scale_r[i] = inertia > 0.0 ? 1.0 / std::sqrt(inertia) : 0.0;
  }

  int **bondlist = in.bonds.bondlist;
  for (int p = 0; p < in.nbonds && !tangents_vary; p++) {
    const int type = bondlist[in.bonds.bonds[p].n][2];
    if (type > 0)
      with_law(in.plasticity[type].law, [&](auto law) { tangents_vary = law.state_tangent; });
  }
  if (tangents_vary) {
    tangent.assign(TANGENTS * static_cast<size_t>(in.nbonds), 0.0);
    each_bond([&](int p, int, int, int type, const Kinematics &kin, const double *) {
      const double *ref = in.bonds.history + static_cast<size_t>(p) * in.bonds.nhistory;
      const double d0 = ref[REF_D0];
      with_law(in.plasticity[type].law, [&](auto law) {
        const Section &sec = in.sections[type];
        law.elastic_tangent(sec.law, in.plasticity[type], d0,
                            centroid_stretch(sec, kin.len - d0, kin.th[2]), kin.th[1], kin.th[2],
                            ref, &tangent[TANGENTS * static_cast<size_t>(p)]);
      });
    });
  }

  if (in.poisson) {
    // the links' directions summed per atom (ghosts from their owners), and each link's
    // transverse weight from them, as the coupling computes it
    strain_sums.resize(atom->nmax);
    dual_sums.resize(atom->nmax);
    for (int i = 0; i < atom->nmax; i++) {
      strain_sums[i] = in.scratch[i];
      dual_sums[i] = in.scratch[i] + 12;
    }
    double **x = in.bonds.x;
    if (in.tangent) tangent_directions();
    for (int i = 0; i < nlocal; i++) std::fill(strain_sums[i], strain_sums[i] + 6, 0.0);
    for (int p = 0; p < in.nbonds; p++) {
      const auto &[n, a, b] = in.bonds.bonds[p];
      const int type = bondlist[n][2];
      if (type <= 0) continue;
      double t[3];
      unit_bond_vector(x, a, b, t);
      const double area = link_area(p, type);
      if (a < nlocal) add_dyad(strain_sums[a], area, direction(p, 0, t));
      if (b < nlocal) add_dyad(strain_sums[b], area, direction(p, 1, t));
    }
    lmp->comm->forward_comm_array(6, strain_sums.data());
    atom_scale.assign(nall, 1.0);
    if (symmetric())
      for (int i = 0; i < nall; i++) {
        const double area = strain_sums[i][0] + strain_sums[i][1] + strain_sums[i][2];
        atom_scale[i] = area > 0.0 ? 1.0 / area : 0.0;
      }
    weight.assign(in.nbonds, 0.0);
    link_increment.assign(3 * static_cast<size_t>(in.nbonds), 0.0);
    for (int p = 0; p < in.nbonds; p++) {
      const auto &[n, a, b] = in.bonds.bonds[p];
      if (bondlist[n][2] <= 0) continue;
      double t[3];
      unit_bond_vector(x, a, b, t);
      const double w = weighted(p, t, strain_sums, 0);
      weight[p] = w > PRESENT ? w : 0.0;
    }
  }
}

/* ----------------------------------------------------------------------
   tangent weights: every link's tangent-plane direction at its two atoms, as the
   coupling computes it (dem_shell_tangent.h), from the atoms' reference normals
------------------------------------------------------------------------- */

void StiffnessOperator::tangent_directions()
{
  double **x = in.bonds.x, **quat = in.bonds.quat;
  int **bondlist = in.bonds.bondlist;
  link_dirs.assign(6 * static_cast<size_t>(in.nbonds), 0.0);
  for (int p = 0; p < in.nbonds; p++) {
    const auto &[n, a, b] = in.bonds.bonds[p];
    if (bondlist[n][2] <= 0) continue;
    const double *ref = in.bonds.history + static_cast<size_t>(p) * in.bonds.nhistory;
    double t[3];
    unit_bond_vector(x, a, b, t);
    for (const int end : {0, 1}) {
      const int i = end ? b : a;
      double fq[4], chord[3], normal[3];
      qmul(quat[i], ref + (end ? REF_PB : REF_PA), fq);
      frame_column(fq, 0, chord);
      rotate_by(quat[i], in.reference_normal[i], normal);
      tangent_direction(t, chord, normal, tangent_tilt(dot3(normal, chord)),
                        &link_dirs[6 * static_cast<size_t>(p) + 3 * end]);
    }
  }
}

/* ---------------------------------------------------------------------- */

double StiffnessOperator::weighted(int p, const double *t, const std::vector<double *> &sums,
                                   int offset) const
{
  const auto &[n, a, b] = in.bonds.bonds[p];
  if (symmetric())
    return transverse_one(direction(p, 0, t), sums[a] + offset) * atom_scale[a] +
        transverse_one(direction(p, 1, t), sums[b] + offset) * atom_scale[b];
  if (!in.tangent) return transverse(t, sums[a] + offset, sums[b] + offset);
  return transverse_one(direction(p, 0, t), sums[a] + offset) +
      transverse_one(direction(p, 1, t), sums[b] + offset);
}

/* ---------------------------------------------------------------------- */

double StiffnessOperator::link_area(int p, int type) const
{
  if (!symmetric()) return 1.0;
  return in.bonds.history[static_cast<size_t>(p) * in.bonds.nhistory + REF_D0] *
      in.bonds.link_width[type];
}

/* ---------------------------------------------------------------------- */

StiffnessOperator::~StiffnessOperator() = default;

/* ----------------------------------------------------------------------
   f(position, a, b, type, kinematics, r) for every acting bond, in evaluation order,
   the kinematics computed a chunk at a time by the first pass
------------------------------------------------------------------------- */

template <class F> void StiffnessOperator::each_bond(F &&f)
{
  double **x = in.bonds.x;
  int **bondlist = in.bonds.bondlist;
  Kinematics kin;
  for (int lo = 0; lo < in.nbonds; lo += CHUNK) {
    const int hi = std::min(lo + CHUNK, in.nbonds);
    ring.range<false>(in.bonds, lo, hi);
    for (int p = lo; p < hi; p++) {
      const auto &[n, a, b] = in.bonds.bonds[p];
      const int type = bondlist[n][2];
      if (type <= 0) continue;
      slot_block(ring.ring(), p & ring.mask()).kinematics(slot_lane(p & ring.mask()), kin);
      const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
      f(p, a, b, type, kin, r);
    }
  }
}

/* ---------------------------------------------------------------------- */

void StiffnessOperator::spring_tangent(int p, double k[TANGENTS]) const
{
  if (tangents_vary) {
    for (int c = 0; c < TANGENTS; c++) k[c] = tangent[TANGENTS * static_cast<size_t>(p) + c];
    return;
  }
  const int type = in.bonds.bondlist[in.bonds.bonds[p].n][2];
  const double d0 = in.bonds.history[static_cast<size_t>(p) * in.bonds.nhistory + REF_D0];
  ElasticLaw::elastic_tangent(in.sections[type].law, in.plasticity[type], d0, 0.0, 0.0, 0.0,
                              nullptr, k);
}

/* ---------------------------------------------------------------------- */

void StiffnessOperator::scaled_increments(double **v, int a, int b, const Kinematics &kin,
                                          const double *r, double q[6]) const
{
  // v holds mass-scaled increments: the particles' own are v / sqrt(m), v / sqrt(I)
  double ua[3], wa[3], ub[3], wb[3];
  for (int c = 0; c < 3; c++) {
    ua[c] = v[a][c] * scale_t[a];
    wa[c] = v[a][3 + c] * scale_r[a];
    ub[c] = v[b][c] * scale_t[b];
    wb[c] = v[b][3 + c] * scale_r[b];
  }
  increments(kin, r, ua, wa, ub, wb, q);
}

/* ----------------------------------------------------------------------
   the Poisson coupling's sums for the product with v: per atom, its links' strain and
   curvature increments times t t^T (the transverse means), exchanged; then per atom the
   transposed terms' sums, exchanged
------------------------------------------------------------------------- */

void StiffnessOperator::poisson_passes(double **v)
{
  for (int i = 0; i < nlocal; i++) {
    std::fill(strain_sums[i], strain_sums[i] + 12, 0.0);
    std::fill(dual_sums[i], dual_sums[i] + 12, 0.0);
  }
  each_bond([&](int p, int a, int b, int type, const Kinematics &kin, const double *r) {
    double q[6];
    scaled_increments(v, a, b, kin, r, q);
    to_centroid(in.sections[type], q);
    link_increment[3 * static_cast<size_t>(p)] = q[0];
    link_increment[3 * static_cast<size_t>(p) + 1] = q[4];
    link_increment[3 * static_cast<size_t>(p) + 2] = q[5];
    const double d0 = in.bonds.history[static_cast<size_t>(p) * in.bonds.nhistory + REF_D0];
    const double t[3] = {r[0] / kin.len, r[1] / kin.len, r[2] / kin.len};
    const double area = link_area(p, type);
    for (const int end : {0, 1}) {
      const int i = end ? b : a;
      if (i >= nlocal) continue;
      add_dyad(strain_sums[i], area * q[0] / d0, direction(p, end, t));
      add_dyad(strain_sums[i] + 6, area * q[4] / d0, direction(p, end, t));
    }
  });
  lmp->comm->forward_comm_array(12, strain_sums.data());

  double **x = in.bonds.x;
  int **bondlist = in.bonds.bondlist;
  for (int p = 0; p < in.nbonds; p++) {
    const auto &[n, a, b] = in.bonds.bonds[p];
    const int type = bondlist[n][2];
    if (type <= 0 || weight[p] == 0.0) continue;
    const double q0 = link_increment[3 * static_cast<size_t>(p)];
    const double q4 = link_increment[3 * static_cast<size_t>(p) + 1];
    const double q5 = link_increment[3 * static_cast<size_t>(p) + 2];
    double k[TANGENTS];
    spring_tangent(p, k);
    const Section &sec = in.sections[type];
    const double d0 = in.bonds.history[static_cast<size_t>(p) * in.bonds.nhistory + REF_D0];
    const double factor = sec.plane_stress * sec.nu * d0 / (symmetric() ? 1.0 : weight[p]);
    const double zeta[2] = {factor * (k[0] * q0 + k[1] * q4 + k[3] * q5),
                            factor * (k[1] * q0 + k[2] * q4 + k[4] * q5)};
    double t[3];
    unit_bond_vector(x, a, b, t);
    for (const int end : {0, 1}) {
      const int i = end ? b : a;
      if (i >= nlocal) continue;
      add_dyad(dual_sums[i], zeta[0], direction(p, end, t));
      add_dyad(dual_sums[i] + 6, zeta[1], direction(p, end, t));
    }
  }
  lmp->comm->forward_comm_array(12, dual_sums.data());
}

/* ---------------------------------------------------------------------- */

void StiffnessOperator::apply(double **v, double *y)
{
  lmp->comm->forward_comm_array(6, v);
  if (in.poisson) poisson_passes(v);

  each_bond([&](int p, int a, int b, int type, const Kinematics &kin, const double *r) {
    double q[6];
    scaled_increments(v, a, b, kin, r, q);
    const Section &sec = in.sections[type];
    to_centroid(sec, q);
    const double d0 = in.bonds.history[static_cast<size_t>(p) * in.bonds.nhistory + REF_D0];
    double k[TANGENTS];
    spring_tangent(p, k);
    double g[6];
    g[0] = k[0] * q[0] + k[1] * q[4] + k[3] * q[5];
    g[4] = k[1] * q[0] + k[2] * q[4] + k[4] * q[5];
    g[5] = k[3] * q[0] + k[4] * q[4] + k[5] * q[5];
    if (in.poisson) {
      /* plane stress: the springs act on P q, the bond's own increment and the
         transverse means (c (q + nu d0 mean) when the link has transverse links); the
         symmetric part (D P + P^T D) / 2 of the coupled stiffness */
      const double t[3] = {r[0] / kin.len, r[1] / kin.len, r[2] / kin.len};
      double pq[2] = {q[0], q[4]};
      double own = 1.0;
      if (weight[p] > 0.0) {
        own = sec.plane_stress;
        const double scale = sec.nu * d0 / (symmetric() ? 1.0 : weight[p]);
        pq[0] = own * (q[0] + scale * weighted(p, t, strain_sums, 0));
        pq[1] = own * (q[4] + scale * weighted(p, t, strain_sums, 6));
      }
      // the in-plane rotation is not coupled (P is the identity on it)
      const double dpq[3] = {k[0] * pq[0] + k[1] * pq[1] + k[3] * q[5],
                             k[1] * pq[0] + k[2] * pq[1] + k[4] * q[5],
                             k[3] * pq[0] + k[4] * pq[1] + k[5] * q[5]};
      const double area = link_area(p, type);
      const double ptdq[2] = {own * g[0] + area * weighted(p, t, dual_sums, 0) / d0,
                              own * g[4] + area * weighted(p, t, dual_sums, 6) / d0};
      g[0] = 0.5 * (dpq[0] + ptdq[0]);
      g[4] = 0.5 * (dpq[1] + ptdq[1]);
      g[5] = 0.5 * (dpq[2] + g[5]);
    }
    const double ks = sec.GA2 / d0;
    g[1] = ks * q[1];
    g[2] = ks * q[2];
    g[3] = sec.GJ / d0 * q[3];
    g[5] -= sec.offset * g[0];
    double fa[3], ta[3], fb[3], tb[3];
    scatter(kin, r, g, fa, ta, fb, tb);
    if (a < nlocal) {
      double *ya = y + 6 * static_cast<size_t>(a);
      for (int c = 0; c < 3; c++) {
        ya[c] += fa[c] * scale_t[a];
        ya[3 + c] += ta[c] * scale_r[a];
      }
    }
    if (b < nlocal) {
      double *yb = y + 6 * static_cast<size_t>(b);
      for (int c = 0; c < 3; c++) {
        yb[c] += fb[c] * scale_t[b];
        yb[3 + c] += tb[c] * scale_r[b];
      }
    }
  });

  for (const ContactBlock &block : contacts) {
    const int i = block.atom;
    const double s = scale_t[i];
    const double u[3] = {v[i][0] * s, v[i][1] * s, v[i][2] * s};
    const double *k = block.k;
    double *yi = y + 6 * static_cast<size_t>(i);
    yi[0] += (k[0] * u[0] + k[3] * u[1] + k[4] * u[2]) * s;
    yi[1] += (k[3] * u[0] + k[1] * u[1] + k[5] * u[2]) * s;
    yi[2] += (k[4] * u[0] + k[5] * u[1] + k[2] * u[2]) * s;
  }
  for (int i = 0; i < nlocal; i++)
    if (!moves(i)) std::fill(y + 6 * static_cast<size_t>(i), y + 6 * static_cast<size_t>(i) + 6, 0.0);
}

}    // namespace DEMShell
