/* -*- c++ -*- ----------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   bond_style dem/shell: one layer of particles carrying normal, shear, twist and
   bending springs (Goto, Arai, Nagata), co-rotational with quaternions. This unit is the
   LAMMPS interface (settings, coefficients, init, single, restart, data) and the
   evaluation; the units it drives are listed in README's Architecture section.
------------------------------------------------------------------------- */

#ifdef BOND_CLASS
// clang-format off
BondStyle(dem/shell,BondDEMShell);
// clang-format on
#else

#ifndef LMP_BOND_DEM_SHELL_H
#define LMP_BOND_DEM_SHELL_H

#include "bond.h"
#include "dem_shell_first_pass.h"
#include "dem_shell_fracture.h"
#include "dem_shell_order.h"
#include "dem_shell_stiffness.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class BondDEMShell : public Bond {
 public:
  BondDEMShell(class LAMMPS *);
  ~BondDEMShell() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double equilibrium_distance(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  double single(int, double, int, int, double &) override;
  double memory_usage() override;
  // "critical_timestep": the estimate of the last setup or re-estimate (0 before the
  // first); "gershgorin_timestep": the Gershgorin bound beside it
  void *extract(const char *, int &) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;

  // a bond's normal stiffness E db h / d0 for the stiffest type at its longest bond
  // (contact defaults); collective, and it needs the ghost atoms (call it at a setup)
  double typical_normal_stiffness();

  // the stable time step of the lattice as it is now (see doc/bond_dem_shell.md, Stable
  // time step), the atoms of the group `groupbit` moving; collective. `warm`: per local
  // atom 6 values, the Lanczos warm start (lanczos_largest), or null
  struct TimestepEstimate {
    double critical = 0.0;      // 2 / sqrt(lambda): the estimate
    double gershgorin = 0.0;    // the bonds' Gershgorin bound (no contacts)
    double lambda = 0.0;        // estimate of the largest eigenvalue of M^-1/2 K M^-1/2
    double residual = 0.0;      // its Lanczos residual bound, relative
    double damping = 0.0;       // bound of the highest mode's damping ratio (dashpots)
    int iterations = 0;         // Lanczos iterations
    bool converged = false;
    bigint contacts = 0;        // atoms with contact stiffness (walls, pair contacts)
    double seconds = 0.0;       // wall time of the estimate
    // each fix dem/shell/wall and the atoms of its group touching it that were counted
    std::vector<std::pair<class FixDEMShellWall *, bigint>> walls;
    double contact_dashpot = 0.0;    // largest dashpot over mass of an atom's contacts
    double stiffening = 1.0;         // the bonds' stiffening then (bond_stiffening)
  };
  const TimestepEstimate &estimate_timestep(int groupbit, double **warm = nullptr);
  const TimestepEstimate &last_estimate() const { return estimate; }
  // the bonds' stiffening now (dem_shell_timestep.h), the same on every rank
  double stiffening();

 protected:
  // per type input
  double *youngs, *poisson, *thickness, *width, *damping;
  double *offset;           // per type, the strips' centroid along e2 (bond_coeff offset)
  double **frame_normal;    // per type, shell normal of its bonds; zero: the atoms' normals
  DEMShell::Plasticity *plasticity;    // per type, the law's coefficients (dem_shell_laws.h)
  DEMShell::Section *section;          // per type, derived section constants
  double *r0_max;    // per type, largest reference length seen (ghost cutoff)
  int *cell_consistent;    // per type, bond_coeff ... cells consistent (else lumped)
  double *drilling;        // per type, the share of the strip's own in-plane bending kept
                           // with consistent cells (bond_coeff ... drilling; else 1)

  std::string normal_name;    // fix property/atom d2_ array holding shell normals
  int normal_index;
  bool contact_after_break;   // broken bonds leave the special lists (pair contact on)
  bool nan_guard;             // stop at a bond whose force is not finite
  bool timestep_warn;         // a time step above the estimate warns (else: an error)
  bool nonfinite_seen;        // a bond's force or torque was not finite this step
  double critical_dt;         // estimate of the stable time step
  double gershgorin_dt;       // the Gershgorin bound beside it
  bool estimate_pending;      // estimate at the next setup force evaluation (unless a fix
                              // dem/shell/timestep has made one this setup)
  bool report_pending;        // print the estimate and check the time step at setup
  TimestepEstimate estimate;
  double **contact_scratch;   // per atom, contact stiffness summed (reverse communication)

  DEMShell::EvaluationOrder order;
  class FixDEMShellHistory *history;    // per-bond rows in evaluation order
  DEMShell::Fracture fracture;
  DEMShell::FirstPass first_pass;
  class FixDEMShellPoisson *poisson_fix;    // the Poisson coupling, if defined

  /* the consistent cell coupling (bond_dem_shell_cells.cpp): per bond, after the laws'
     history (at cell_slot), whether it has looked for its cells and per cell (side) the
     partner link's atom IDs k (next to a) and l (next to b, 0: no cell), its reference
     length and the coupling's coefficient E' h W / 6; per position and side the partner
     atoms' indices and the partner's position where this rank evaluates it (else -1) */
  enum { CELL_SEARCHED = 0, CELL_SIDES = 1, CELL_K = 0, CELL_L = 1, CELL_D0 = 2, CELL_C = 3,
         CELL_SIDE_VALUES = 4, CELL_MAX_SIDES = 2,
         CELL_SLOTS = CELL_SIDES + CELL_MAX_SIDES * CELL_SIDE_VALUES };
  bool cells_any;    // some type couples its cells
  int cell_slot;
  std::vector<int> cell_atoms, cell_partners;    // per position and side
  std::vector<double> cell_strains;              // per position, length and strain now
  int cell_atom(int, tagint, tagint, tagint);
  void find_cell_partners();
  void map_cells();
  void couple_cells();

  void allocate();
  void update_section(int);
  std::string coeff_text(int) const;
  void attach_history();
  double dissipated_work_total();
  void map_bonds();
  void capture_reference(int, int, int, double *);
  void estimate_r0_max();
  std::vector<double> longest_bond_per_type();
  void report_timestep();
  std::vector<DEMShell::ContactBlock> contact_blocks(int groupbit, TimestepEstimate &);
  void check_finite();
  DEMShell::FirstPassInputs first_pass_inputs() const;
  void eval_range(int, int, bool, int, const DEMShell::Transverse *);
  template <class Law, bool DAMP> void eval_flags(int, int, int, const DEMShell::Transverse *);
  template <class Law, bool DAMP, int EVFLAG, int NEWTON_BOND, bool POISSON>
  void eval(int, int, const DEMShell::Transverse *);
  template <class Law, bool DAMP, int EVFLAG, bool POISSON, class Motions, class Overturned,
            class Apply>
  void eval_lanes(int, int, const DEMShell::Transverse *, Motions &, Overturned &, Apply &);
};

}    // namespace LAMMPS_NS

#endif
#endif
