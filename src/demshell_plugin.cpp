/* ----------------------------------------------------------------------
   demshell: registers the project's styles with LAMMPS (plugin entry point).
------------------------------------------------------------------------- */

#include "lammpsplugin_api.h"

#include "bond_dem_shell.h"
#include "fix_dem_shell_history.h"
#include "fix_dem_shell_poisson.h"
#include "fix_dem_shell_timestep.h"
#include "fix_dem_shell_wall.h"
#include "fix_nve_dem_shell.h"
#include "pair_dem_shell_contact.h"
#include "lammps.h"

using namespace LAMMPS_NS;

#ifndef DEMSHELL_LAMMPS_VERSION
#error "DEMSHELL_LAMMPS_VERSION must name the LAMMPS version, e.g. \"22 Jul 2025\""
#endif

namespace {
void *bond_dem_shell_creator(void *lmp)
{
  return new BondDEMShell(static_cast<LAMMPS *>(lmp));
}

void *pair_dem_shell_contact_creator(void *lmp)
{
  return new PairDEMShellContact(static_cast<LAMMPS *>(lmp));
}

void *fix_dem_shell_poisson_creator(void *lmp, int argc, char **argv)
{
  return new FixDEMShellPoisson(static_cast<LAMMPS *>(lmp), argc, argv);
}

void *fix_dem_shell_timestep_creator(void *lmp, int argc, char **argv)
{
  return new FixDEMShellTimestep(static_cast<LAMMPS *>(lmp), argc, argv);
}

void *fix_dem_shell_wall_creator(void *lmp, int argc, char **argv)
{
  return new FixDEMShellWall(static_cast<LAMMPS *>(lmp), argc, argv);
}

void *fix_nve_dem_shell_creator(void *lmp, int argc, char **argv)
{
  return new FixNVEDEMShell(static_cast<LAMMPS *>(lmp), argc, argv);
}

void *fix_dem_shell_history_sync_creator(void *lmp, int argc, char **argv)
{
  return new FixDEMShellHistory(static_cast<LAMMPS *>(lmp), argc, argv);
}

const char AUTHOR[] = "demshell developers";
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_plugin = reinterpret_cast<lammpsplugin_regfunc>(regfunc);
  lammpsplugin_t plugin{};
  plugin.version = DEMSHELL_LAMMPS_VERSION;
  plugin.author = AUTHOR;
  plugin.handle = handle;

  plugin.style = "bond";
  plugin.name = "dem/shell";
  plugin.info = "bonded-DEM thin shell bond: normal, shear, twist and bending springs";
  plugin.creator.v1 = &bond_dem_shell_creator;
  register_plugin(&plugin, lmp);

  plugin.style = "pair";
  plugin.name = "dem/shell/contact";
  plugin.info = "repulsion of touching shell parts, summed per atom in partner-ID order";
  plugin.creator.v1 = &pair_dem_shell_contact_creator;
  register_plugin(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "dem/shell/poisson";
  plugin.info = "Poisson coupling of dem/shell bonds (plane stress)";
  plugin.creator.v2 = &fix_dem_shell_poisson_creator;
  register_plugin(&plugin, lmp);

  plugin.name = "dem/shell/wall";
  plugin.info = "planar rigid wall with mass (or fixed) in penalty contact with particles";
  plugin.creator.v2 = &fix_dem_shell_wall_creator;
  register_plugin(&plugin, lmp);

  plugin.name = "dem/shell/timestep";
  plugin.info = "time step as a fraction of dem/shell's estimate of the critical step";
  plugin.creator.v2 = &fix_dem_shell_timestep_creator;
  register_plugin(&plugin, lmp);

  plugin.name = "DEMSHELL_HISTORY_SYNC";
  plugin.info = "internal: writes bond_style dem/shell's per-bond history back to the atoms";
  plugin.creator.v2 = &fix_dem_shell_history_sync_creator;
  register_plugin(&plugin, lmp);

  plugin.name = "nve/dem/shell";
  plugin.info = "velocity Verlet for bpm/sphere particles with exact rotation of the step";
  plugin.creator.v2 = &fix_nve_dem_shell_creator;
  register_plugin(&plugin, lmp);
}
