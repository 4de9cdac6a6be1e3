#!/bin/bash
# Instructions per bond-step of the tube crush (examples/cylinder_impact: 17 x 156, Ludwik 9
# fibres with the Poisson coupling, 5287 bonds), serial under callgrind, collecting only
# inside the bond style's compute() (its exact name: a pattern would also match the lambda
# through which the Poisson schedule runs the second pass, and each match toggles
# collection): the deck as it is (without its dumps) run for 300 and for 900 steps; the
# difference of the two counts over 600 x 5287 is one bond-step of steps 300-900 of the
# crush (the wall touches the tube at step 0).
#   doc/studies/kernel_cost/tube_callgrind.sh PLUGIN_DIR WORKDIR
# PLUGIN_DIR holds the (unstripped) demshellplugin.so to load; run from the repository.
set -e
plugin=$(realpath "$1"); work=$(realpath -m "$2"); repo=$(pwd)
site=$(.venv/bin/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
mkdir -p "$work" && cd "$work"
ln -sf "$repo/examples/cylinder_impact/cylinder.data" .
for n in 300 900; do
  sed -e "s/^run .*/run $n/" -e '/^dump\|^dump_modify\|^write_dump/d' \
      "$repo/examples/cylinder_impact/cylinder.in" > tube_$n.in
  LD_LIBRARY_PATH="$repo/.venv/lib" LAMMPS_PLUGIN_PATH="$plugin" valgrind --tool=callgrind \
      --callgrind-out-file=tube_$n.cg '--toggle-collect=LAMMPS_NS::BondDEMShell::compute(int, int)' \
      "$site/lammps/lmp" -in tube_$n.in -log tube_$n.log -screen none > /dev/null 2>&1
done
a=$(sed -n 's/^summary: //p' tube_300.cg); b=$(sed -n 's/^summary: //p' tube_900.cg)
bonds=$(sed -n 's/^ *\([0-9]*\) bonds$/\1/p' tube_300.log | head -1)
python3 -c "print(f'{($b - $a) / (600 * $bonds):.1f} instructions per bond-step ({$bonds} bonds)')"
