/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   The lattice's stiffness linearised about its current state, as a matrix-free product
   with the mass-scaled matrix A = M^-1/2 K M^-1/2 (6 degrees of freedom per particle:
   translation with the mass m, rotation with the rotary inertia 0.4 m r^2), for the
   estimate of the stable time step (dem_shell_timestep.h).

   Bonds: each bond's springs about its current mid frame, with their elastic tangent
   (the law's elastic_tangent: constant for the elastic and perfect laws, the Ludwik
   fibres' nominal-stress slope, which grows as links shorten; with width_layers the
   in-plane bending and its coupling to the normal force and bending are the fibres' too), the exact map between
   the particles' rotations and the rotation vector (arc = (|theta|/2)/sin(|theta|/2)
   across theta), the shear spring's lever about the mid frame; the stress (geometric)
   stiffness of loaded bonds is left out. Poisson coupling: the plane-stress operator of
   fix dem/shell/poisson linearised (the transverse means of the links' strain and
   curvature), symmetrised: (D P + P^T D)/2, whose largest eigenvalue bounds the real part
   of every eigenvalue of the coupled (slightly unsymmetric) operator; two extra ghost
   exchanges per product. Contacts: symmetric 3 x 3 translational blocks of the atoms in
   contact (walls, pair contacts), given by the caller.

   Every local atom sums its bonds in evaluation order (the same on every rank that owns
   it, see dem_shell_order.h) and ghost values come by forward communication, so the
   product is the same bit for bit on any number of ranks. Needs newton_bond off (every
   rank holds every bond of its atoms).
------------------------------------------------------------------------- */

#ifndef DEMSHELL_STIFFNESS_H
#define DEMSHELL_STIFFNESS_H

#include "dem_shell_first_pass.h"

#include <vector>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace DEMShell {

// a local atom's translational contact stiffness, symmetric: xx yy zz xy xz yz
struct ContactBlock {
  int atom;
  double k[6];
};

struct StiffnessInputs {
  FirstPassInputs bonds;           // positions, quaternions, bonds, history rows
  int nbonds;
  const Section *sections;         // per bond type
  const Plasticity *plasticity;    // per bond type
  bool poisson;                    // fix dem/shell/poisson is defined
  bool tangent;                    // with its tangent weights (else chord)
  double **reference_normal;       // their atoms' reference normals, ghosts' too
  const int *mask;                 // atoms of the group `groupbit` move, the others are held
  int groupbit;
  // with the Poisson coupling: per-atom scratch of at least 24 values (nmax rows) the
  // passes may overwrite (the coupling's own sums, which every evaluation makes anew)
  double **scratch;
};

class StiffnessOperator {
 public:
  // the bonds' tangents and, with the Poisson coupling, the links' transverse weights;
  // `ring` is the first pass the bonds' kinematics are computed in (overwritten)
  StiffnessOperator(LAMMPS_NS::LAMMPS *, const StiffnessInputs &, FirstPass &ring,
                    std::vector<ContactBlock> contacts);
  ~StiffnessOperator();
  StiffnessOperator(const StiffnessOperator &) = delete;
  StiffnessOperator &operator=(const StiffnessOperator &) = delete;

  // y += A v on the local atoms (nlocal x 6, row-major); v: per atom (nmax rows of 6),
  // whose ghost rows this sets by forward communication; held atoms' rows of y are zeroed
  void apply(double **v, double *y);
  // whether local atom i moves
  bool moves(int i) const { return (in.mask[i] & in.groupbit) != 0; }

 private:
  LAMMPS_NS::LAMMPS *lmp;
  StiffnessInputs in;
  FirstPass &ring;
  std::vector<ContactBlock> contacts;
  int nlocal, nall;
  std::vector<double> scale_t, scale_r;    // 1/sqrt(m), 1/sqrt(I) of local and ghost atoms
  // per bond (Ludwik) the springs' tangent, as the laws' elastic_tangent gives it
  static constexpr int TANGENTS = 6;
  std::vector<double> tangent;
  bool tangents_vary;
  // Poisson coupling: each link's transverse weight W (0: uniaxial), its strain,
  // curvature and in-plane rotation increments of the product, and per atom (nmax rows)
  // the sums over its links of (eps, kappa) t t^T and of the transposed terms
  std::vector<double> weight, link_increment;
  // tangent weights: each link's tangent-plane direction at atom a and at atom b
  std::vector<double> link_dirs;
  std::vector<double *> strain_sums, dual_sums;    // rows of the scratch: 12 values each
  /* symmetric transverse strains (in.bonds.link_width set): per atom, ghosts too, 1 over
     its links' total area, by which its sums are scaled; with the mean, 1 */
  std::vector<double> atom_scale;
  bool symmetric() const { return in.bonds.link_width != nullptr; }
  // the weight of bond p's terms in its atoms' sums: its area d0 db, or 1 with the mean
  double link_area(int p, int type) const;

  void spring_tangent(int p, double k[TANGENTS]) const;
  // bond (a, b)'s deformation increments q for the mass-scaled increments v
  void scaled_increments(double **v, int a, int b, const Kinematics &kin, const double *r,
                         double q[6]) const;
  template <class F> void each_bond(F &&f);
  // the direction bond p is weighted with at its end (0: a, 1: b); t its chord direction
  const double *direction(int p, int end, const double *t) const
  {
    return in.tangent ? &link_dirs[6 * static_cast<size_t>(p) + 3 * end] : t;
  }
  // sum over the links of a and b of their sums' values (offset in the rows) weighted
  // by sin^2 of their angle to bond p, each atom's scaled by atom_scale
  double weighted(int p, const double *t, const std::vector<double *> &sums, int offset) const;
  void poisson_passes(double **v);
  void tangent_directions();
};

}    // namespace DEMShell

#endif
