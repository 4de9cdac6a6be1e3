/* ----------------------------------------------------------------------
   demshell: bonded-DEM thin shells for LAMMPS.
   Coefficients of the material laws, see dem_shell_laws.h.
------------------------------------------------------------------------- */

#include "dem_shell_laws.h"

#include "error.h"
#include "lammps.h"
#include "utils.h"

#include <cmath>
#include <vector>

using namespace LAMMPS_NS;

namespace DEMShell {

/* ---------------------------------------------------------------------- */

const char *CoeffReader::word(const char *usage)
{
  if (next >= narg) utils::missing_cmd_args(FLERR, usage, lmp->error);
  return arg[next++];
}

double CoeffReader::value(const char *text) const
{
  return utils::numeric(FLERR, text, false, lmp);
}

double CoeffReader::positive(const char *usage, const char *what)
{
  const char *text = word(usage);
  const double v = value(text);
  if (!(v > 0.0) || !std::isfinite(v)) fail(fmt::format("{} = {} must be finite and > 0", what, text));
  return v;
}

double CoeffReader::non_negative(const char *usage, const char *what)
{
  const char *text = word(usage);
  const double v = value(text);
  if (!(v >= 0.0) || !std::isfinite(v))
    fail(fmt::format("{} = {} must be finite and >= 0", what, text));
  return v;
}

int CoeffReader::integer(const char *usage)
{
  return utils::inumeric(FLERR, word(usage), false, lmp);
}

void CoeffReader::fail(const std::string &message) const
{
  lmp->error->all(FLERR, "bond_coeff dem/shell: " + message);
}

/* ----------------------------------------------------------------------
   plastic perfect stress S | strain e
------------------------------------------------------------------------- */

void PerfectLaw::parse(CoeffReader &in, double E, Plasticity &pl)
{
  const char *usage = "bond_coeff dem/shell plastic perfect stress|strain V";
  const std::string kind = in.word(usage);
  if (kind == "stress")
    pl.sigma_y = in.positive(usage, "yield stress");
  else if (kind == "strain")
    pl.sigma_y = E * in.positive(usage, "yield strain");
  else
    in.fail(fmt::format("plastic perfect: yield given as '{}', expected 'stress' or 'strain'", kind));
}

std::string PerfectLaw::text(const Plasticity &pl)
{
  return fmt::format(" plastic perfect stress {:.17g}", pl.sigma_y);
}

/* ----------------------------------------------------------------------
   plastic ludwik sigma_y K n, layers N
------------------------------------------------------------------------- */

void LudwikLaw::parse(CoeffReader &in, double /*E*/, Plasticity &pl)
{
  const char *usage = "bond_coeff dem/shell plastic ludwik sigma_y K n";
  pl.sigma_y = in.positive(usage, "Ludwik yield stress sigma_y");
  pl.K = in.non_negative(usage, "Ludwik hardening coefficient K");
  const char *n = in.word(usage);
  pl.n = in.value(n);
  if (!(pl.n > 0.0 && pl.n <= 1.0))
    in.fail(fmt::format("Ludwik hardening exponent n = {} must lie in (0, 1]", n));
}

bool LudwikLaw::keyword(const std::string &key, CoeffReader &in, Plasticity &pl)
{
  if (key != "layers") return false;
  pl.nlayer = in.integer("bond_coeff dem/shell layers");
  if (pl.nlayer < 3 || pl.nlayer > MAX_LAYERS)
    in.fail(fmt::format("layers N = {} must lie in 3..{} (Gauss-Lobatto points through the "
                        "thickness; 3 integrate elastic bending exactly)",
                        pl.nlayer, MAX_LAYERS));
  return true;
}

std::string LudwikLaw::text(const Plasticity &pl)
{
  return fmt::format(" plastic ludwik {:.17g} {:.17g} {:.17g} layers {}", pl.sigma_y, pl.K, pl.n,
                     pl.nlayer);
}

/* ---------------------------------------------------------------------- */

int plastic_law(const std::string &name)
{
  int found = -1;
  for_each_law([&](auto law, int index) {
    if (law.plastic && name == law.name) found = index;
  });
  return found;
}

std::string plastic_law_names()
{
  std::vector<std::string> names;
  for_each_law([&](auto law, int) {
    if (law.plastic) names.push_back(fmt::format("'{}'", law.name));
  });
  std::string list;
  for (size_t k = 0; k < names.size(); k++)
    list += (k == 0 ? "" : (k + 1 == names.size() ? " or " : ", ")) + names[k];
  return list;
}

int law_keyword(const std::string &key, CoeffReader &in, Plasticity &pl)
{
  int owner = -1;
  for_each_law([&](auto law, int index) {
    if (owner < 0 && law.keyword(key, in, pl)) owner = index;
  });
  return owner;
}

std::string law_keyword_names()
{
  std::string list;
  for_each_law([&](auto law, int) {
    if (*law.keywords) list += std::string(law.keywords) + ", ";
  });
  return list;
}

std::string law_name(int law)
{
  std::string name;
  with_law(law, [&](auto entry) { name = entry.name; });
  return name;
}

}    // namespace DEMShell
