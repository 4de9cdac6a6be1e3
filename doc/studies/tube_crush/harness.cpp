// drive j2_return / ludwik_return along a strain path read from stdin: lines "ex ey" (true)
#include "dem_shell_material.h"
#include <cstdio>
#include <cstdlib>
using namespace DEMShell;
int main(int argc, char **argv) {
  Plasticity pl{};
  pl.mode = J2; pl.sigma_y = atof(argv[1]); pl.K = atof(argv[2]); pl.n = atof(argv[3]);
  double E = 69.7e9, nu = 0.3;
  double st[4] = {0, 0, 0, 0}, st1[2] = {0, 0};
  double ex, ey;
  while (scanf("%lf %lf", &ex, &ey) == 2) {
    double sy;
    double sx = j2_return(E, nu, pl, ex, ey, st, sy);
    double s1 = ludwik_return(E, pl, ex, st1);
    printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", sx, sy, st[0], st[2], st[3], st[1], s1);
  }
}
