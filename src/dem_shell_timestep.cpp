/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Stable time step, see dem_shell_timestep.h.
------------------------------------------------------------------------- */

#include "dem_shell_timestep.h"

#include "atom.h"
#include "comm.h"
#include "dem_shell_stiffness.h"
#include "lammps.h"
#include "memory.h"
#include "neighbor.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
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
    // an offset strip (bond_coeff offset e) adds kn e^2 to the in-plane bending and
    // couples it to the stretch by kn e, counted with the shear's coupling (an upper bound)
    const double e = std::fabs(sec.offset);
    const double k_rot = std::max({sec.GJ, coupling * sec.EIb, sec.EIi + kn * d0 * e * e}) / d0 +
        ks * d0 * d0 / 4.0;
    const double k_couple = ks * d0 / 2.0 + kn * e;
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

/* ---------------------------------------------------------------------- */

double bond_stiffening(LAMMPS *lmp, const EvaluationOrder &order, const double *rows, int nhistory)
{
  double **x = lmp->atom->x, **quat = lmp->atom->quat;
  int **bondlist = lmp->neighbor->bondlist;
  double local = 1.0, largest = 1.0;
  for (int p = 0; p < order.size(); p++) {
    const auto &[n, a, b] = order.bonds[p];
    if (bondlist[n][2] <= 0) continue;
    const double *ref = rows + static_cast<size_t>(p) * nhistory;
    if (!(ref[REF_D0] > 0.0)) continue;
    const double r[3] = {x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]};
    BondRotation rot;    // the rotation alone: arc = 2 ratio / (1 + w), as bond_kinematics
    bond_rotation(ref + REF_PA, ref + REF_PB, quat[a], quat[b], rot);
    const double length = norm3(r) / ref[REF_D0];
    const double change = std::max(length, 1.0 / length) * 2.0 * rot.inv * rot.ratio;
    local = std::max(local, change * change);
  }
  MPI_Allreduce(&local, &largest, 1, MPI_DOUBLE, MPI_MAX, lmp->world);
  return largest;
}

/* ---------------------------------------------------------------------- */

double reproducible_dot(MPI_Comm world, const double *a, const double *b, long n)
{
  double local_max = 0.0, largest = 0.0;
  for (long k = 0; k < n; k++) local_max = std::max(local_max, std::fabs(a[k] * b[k]));
  MPI_Allreduce(&local_max, &largest, 1, MPI_DOUBLE, MPI_MAX, world);
  if (!(largest > 0.0) || !std::isfinite(largest)) return largest == 0.0 ? 0.0 : largest;
  int exponent;
  std::frexp(largest, &exponent);    // every |term| < 2^exponent
  const double unit = std::ldexp(1.0, exponent - 32), fine = std::ldexp(1.0, exponent - 64);
  long long local[2] = {0, 0}, total[2] = {0, 0};
  for (long k = 0; k < n; k++) {
    const double term = a[k] * b[k];
    const double high = std::nearbyint(term / unit);
    // exact: the term less its nearest multiple of unit (at most unit/2)
    const double rest = term - high * unit;
    local[0] += static_cast<long long>(high);
    local[1] += static_cast<long long>(std::nearbyint(rest / fine));
  }
  MPI_Allreduce(local, total, 2, MPI_LONG_LONG, MPI_SUM, world);
  return static_cast<double>(total[0]) * unit + static_cast<double>(total[1]) * fine;
}

namespace {

// a number in [-1, 1) from an atom ID and a component (splitmix64)
double start_value(long long tag, int component)
{
  uint64_t z = static_cast<uint64_t>(tag) * 6u + static_cast<uint64_t>(component) +
      0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
}

// eigenvalues of the tridiagonal (alpha, beta) below x (Sturm sequence)
int count_below(const std::vector<double> &alpha, const std::vector<double> &beta, double x)
{
  int count = 0;
  double d = 1.0;
  for (size_t j = 0; j < alpha.size(); j++) {
    d = alpha[j] - x - (j > 0 ? beta[j - 1] * beta[j - 1] / d : 0.0);
    if (d == 0.0) d = -1e-300;
    if (d < 0.0) count++;
  }
  return count;
}

/* the largest eigenvalue of the tridiagonal T (alpha, beta) by bisection, and the last
   component of its unit eigenvector by inverse iteration (T - sigma I is negative
   definite for sigma above it, so the elimination needs no pivoting) */
void top_ritz(const std::vector<double> &alpha, const std::vector<double> &beta, double &value,
              double &last, std::vector<double> *vector = nullptr)
{
  const size_t k = alpha.size();
  double lo = alpha[0], hi = alpha[0];
  for (size_t j = 0; j < k; j++) {
    const double radius = (j > 0 ? std::fabs(beta[j - 1]) : 0.0) + (j + 1 < k ? std::fabs(beta[j]) : 0.0);
    lo = std::min(lo, alpha[j] - radius);
    hi = std::max(hi, alpha[j] + radius);
  }
  const int all = static_cast<int>(k);
  for (int it = 0; it < 200; it++) {
    const double mid = 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    if (count_below(alpha, beta, mid) == all) hi = mid;
    else lo = mid;
  }
  value = hi;
  const double sigma = hi + 1e-12 * std::max(std::fabs(hi), std::fabs(lo)) + 1e-300;
  std::vector<double> x(k, 1.0), c(k), rhs(k);
  for (int it = 0; it < 3; it++) {
    rhs = x;
    double pivot = alpha[0] - sigma;
    c[0] = k > 1 ? beta[0] / pivot : 0.0;
    rhs[0] /= pivot;
    for (size_t j = 1; j < k; j++) {
      pivot = alpha[j] - sigma - beta[j - 1] * c[j - 1];
      c[j] = j + 1 < k ? beta[j] / pivot : 0.0;
      rhs[j] = (rhs[j] - beta[j - 1] * rhs[j - 1]) / pivot;
    }
    x[k - 1] = rhs[k - 1];
    for (size_t j = k - 1; j-- > 0;) x[j] = rhs[j] - c[j] * x[j + 1];
    double norm = 0.0;
    for (const double e : x) norm = std::max(norm, std::fabs(e));
    for (double &e : x) e /= norm;
  }
  double norm = 0.0;
  for (const double e : x) norm += e * e;
  last = x[k - 1] / std::sqrt(norm);
  if (vector) {
    vector->resize(k);
    for (size_t j = 0; j < k; j++) (*vector)[j] = x[j] / std::sqrt(norm);
  }
}

/* one step of the recurrence: w = A v - previous u - a v into u's rows (u holds the
   previous vector), then w / b; a = w.v and b = |w| computed unless given (a replay) */
struct LanczosStep {
  double a, b;
};
LanczosStep lanczos_step(MPI_Comm world, StiffnessOperator &op, double **v, double **u, long n,
                         double previous, const LanczosStep *known)
{
  double *w = u[0], *current = v[0];
  for (long k = 0; k < n; k++) w[k] *= -previous;
  op.apply(v, w);
  LanczosStep step{};
  step.a = known ? known->a : reproducible_dot(world, w, current, n);
  for (long k = 0; k < n; k++) w[k] -= step.a * current[k];
  step.b = known ? known->b : std::sqrt(reproducible_dot(world, w, w, n));
  return step;
}

}    // namespace

/* ---------------------------------------------------------------------- */

LanczosResult lanczos_largest(LAMMPS *lmp, StiffnessOperator &op, int max_iterations,
                              double tolerance, double **warm)
{
  Atom *atom = lmp->atom;
  const int nlocal = atom->nlocal;
  const long n = 6L * nlocal;
  MPI_Comm world = lmp->world;
  // two vectors (Paige's form): v the current Lanczos vector, u the previous one, which
  // becomes the next; both with ghost rows, so that they swap
  double **v = nullptr, **u = nullptr;
  lmp->memory->create(v, std::max(atom->nmax, 1), 6, "dem/shell:lanczos_v");
  lmp->memory->create(u, std::max(atom->nmax, 1), 6, "dem/shell:lanczos_u");
  // the start: the ID-made vector, and with `warm` that vector added, each of unit norm
  for (int i = 0; i < nlocal; i++)
    for (int c = 0; c < 6; c++) {
      v[i][c] = op.moves(i) ? start_value(atom->tag[i], c) : 0.0;
      u[i][c] = 0.0;
    }
  double start = std::sqrt(reproducible_dot(world, v[0], v[0], n));
  if (warm && start > 0.0) {
    for (int i = 0; i < nlocal; i++)
      for (int c = 0; c < 6; c++) u[i][c] = op.moves(i) ? warm[i][c] : 0.0;
    const double norm = std::sqrt(reproducible_dot(world, u[0], u[0], n));
    if (norm > 0.0)
      for (long k = 0; k < n; k++) v[0][k] = v[0][k] / start + u[0][k] / norm;
    for (long k = 0; k < n; k++) u[0][k] = 0.0;
    if (norm > 0.0) start = std::sqrt(reproducible_dot(world, v[0], v[0], n));
  }
  LanczosResult result;
  std::vector<double> alpha, beta;
  std::vector<double> first;    // the unit start, for a replay
  if (start > 0.0) {
    for (long k = 0; k < n; k++) v[0][k] /= start;
    if (warm) first.assign(v[0], v[0] + n);
    for (int it = 1; it <= max_iterations; it++) {
      const LanczosStep step =
          lanczos_step(world, op, v, u, n, beta.empty() ? 0.0 : beta.back(), nullptr);
      alpha.push_back(step.a);
      double ritz, last;
      top_ritz(alpha, beta, ritz, last);
      result.ritz = ritz;
      result.residual = step.b * std::fabs(last);
      result.lambda = ritz + result.residual;
      result.iterations = it;
      if (result.residual <= tolerance * ritz || !(step.b > 1e-13 * ritz)) {
        result.converged = true;
        break;
      }
      beta.push_back(step.b);
      // the next vector w / b in u's rows, the current one kept as the previous
      for (long k = 0; k < n; k++) u[0][k] /= step.b;
      std::swap(u, v);
    }
  }
  if (warm && result.iterations > LANCZOS_WARM_REFRESH) {
    /* the top Ritz vector y = sum_j s_j v_j (s: the top eigenvector of the tridiagonal),
       the v_j made again by the same recurrence with the coefficients found */
    std::vector<double> s, y(n, 0.0);
    double ritz, last;
    top_ritz(alpha, beta, ritz, last, &s);
    std::copy(first.begin(), first.end(), v[0]);
    for (long k = 0; k < n; k++) u[0][k] = 0.0;
    const int m = static_cast<int>(alpha.size());
    for (int j = 0; j < m; j++) {
      for (long k = 0; k < n; k++) y[k] += s[j] * v[0][k];
      if (j + 1 == m) break;
      const LanczosStep known{alpha[j], beta[j]};
      lanczos_step(world, op, v, u, n, j > 0 ? beta[j - 1] : 0.0, &known);
      for (long k = 0; k < n; k++) u[0][k] /= known.b;
      std::swap(u, v);
    }
    for (int i = 0; i < nlocal; i++)
      for (int c = 0; c < 6; c++) warm[i][c] = y[6L * i + c];
  }
  lmp->memory->destroy(v);
  lmp->memory->destroy(u);
  return result;
}

}    // namespace DEMShell
