// bond_response<J2, POISSON> of one link driven by (ex, kx) with transverse (ey, ky) from stdin
#include "dem_shell_kernel.h"
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>
using namespace DEMShell;
int main(int argc, char **argv) {
  const double E = 69.7e9, nu = 0.3, h = 0.6e-3, db = 1e-3, d0 = 1e-3;
  Plasticity pl{};
  pl.mode = J2; pl.sigma_y = atof(argv[1]); pl.K = atof(argv[2]); pl.n = atof(argv[3]);
  pl.nlayer = 9; pl.eps_f = 0.0;
  lobatto_rule(pl.nlayer, pl.zeta, pl.weight);
  Section s{};
  const double G = E / (2 * (1 + nu));
  s.law.E = E; s.law.h = h; s.law.area = db * h; s.nu = nu; s.plane_stress = 1 / (1 - nu * nu);
  s.EA = E * db * h; s.GA2 = 2 * G * db * h; s.GJ = G * db * h * h * h / 6; s.EIb = E * db * h * h * h / 12;
  s.EIi = E * h * db * db * db / 12; s.law.inv_EA = 1 / s.EA; s.law.inv_EIb = 1 / s.EIb;
  std::vector<double> ref(H_LAYERS + J2_STRIDE * pl.nlayer, 0.0);
  const double n[3] = {0, 0, 1}, r0[3] = {d0, 0, 0}, qid[4] = {1, 0, 0, 0};
  double fq[4];
  reference_frame(r0, n, n, fq);
  make_reference(d0, fq, qid, qid, ref.data());
  double ex, kx, ey, ky;
  while (scanf("%lf %lf %lf %lf", &ex, &kx, &ey, &ky) == 4) {
    const double r[3] = {d0 * (1 + ex), 0, 0};
    const double th = kx * d0;
    const double qb[4] = {std::cos(th / 2), 0, std::sin(th / 2), 0};
    Kinematics kin;
    bond_kinematics(ref.data(), r, qid, qb, kin);
    Transverse tr{ey, ky, true};
    double fb[3], ta[3], tb[3];
    BondState st{};
    bool broken = false;
    bond_response<J2, false, true, true>(s, pl, ref.data(), kin, r, &tr, nullptr, nullptr, fb, ta, tb, &st, broken);
    printf("%.17g %.17g %.17g %.17g\n", st.fn, st.moment[1], st.stretch, st.rot[1]);
  }
}
