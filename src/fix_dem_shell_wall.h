/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   fix dem/shell/wall: a planar rigid wall with its own mass and equation of motion (or
   fixed), in penalty contact with particles; the impactor of the paper's scenes.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(dem/shell/wall,FixDEMShellWall);
// clang-format on
#else

#ifndef LMP_FIX_DEM_SHELL_WALL_H
#define LMP_FIX_DEM_SHELL_WALL_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

class FixDEMShellWall : public Fix {
 public:
  FixDEMShellWall(class LAMMPS *, int, char **);
  ~FixDEMShellWall() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void reset_dt() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

  // for the time-step estimate: the penalty stiffness per contact, the unit normal, the
  // local atoms of the group that touch the wall (overlap >= 0), and the number of atoms
  // in contact (overlap > 0) at the last step, over all ranks
  double contact_stiffness() const { return stiffness; }
  double contact_damping() const { return zeta; }
  const double *plane_normal() const { return normal; }
  void atoms_touching(std::vector<int> &atoms) const;
  void resolve_stiffness();
  int contact_count() const { return contacts; }

 private:
  // per contributing atom: ID, force, spring energy, contact work (see post_force)
  struct Contribution {
    double id, force, energy, work;
  };
  static_assert(sizeof(Contribution) == 4 * sizeof(double), "sent as 4 doubles");
  std::vector<Contribution> contributions;
  std::vector<double> gathered;
  std::vector<int> counts, offsets, order;
  void sum_in_id_order(double *);

  double normal[3];     // unit normal, pointing to the particles' side
  double position;      // plane: normal . x = position
  double velocity;      // d position / dt, > 0 moving toward the particles
  double mass;          // 0 for a fixed wall
  double stiffness;     // penalty stiffness per contact; 0 = from the bonds
  double zeta;          // contact damping, ratio of critical per particle
  double contact_radius;    // contact starts at this distance; < 0 = particle radius
  double dtv, dtf;

  // per step, summed over ranks: force on the particles, contacts, contact energy
  double force_sum, contact_energy;
  int contacts;
  double dissipated, work;    // cumulative: damping loss, work done on the particles
  double *last_force;         // per atom, its contact force of the last step
};

}    // namespace LAMMPS_NS

#endif
#endif
