#!/bin/bash
# Bond and loop time of the square tube's 1 mm default deck (Ludwik 9 points, Poisson
# coupling, self-contact), its first 20 000 steps on 2 ranks (the first two folds
# forming), with the twist plastic under two plugin builds and with the elastic twist
# spring under the second, interleaved round by round (the host's speed drifts: compare
# within a round).
#   doc/studies/kernel_cost/square_tube_twist_cost.sh BEFORE_DIR AFTER_DIR WORKDIR [ROUNDS]
# BEFORE_DIR, AFTER_DIR hold the demshellplugin.so to load; run from the repository.
set -e
before=$(realpath "$1"); after=$(realpath "$2"); work=$(realpath -m "$3"); rounds=${4:-3}
repo=$(pwd); venv="$repo/.venv"
site=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
mkdir -p "$work"
for twist in plastic elastic; do
  "$venv/bin/python" -c "from pathlib import Path; from demshell.impact_square import SquareTubeImpact, write_square_tube_case; write_square_tube_case(SquareTubeImpact(twist='$twist'), Path('$work/$twist'))"
  sed -e 's/^run .*/run 20000/' -e '/^dump\|^dump_modify\|^write_dump/d' \
      "$work/$twist/square_tube.in" > "$work/$twist/first20k.in"
done
run() {    # label plugin_dir twist
  (cd "$work/$3" && LD_LIBRARY_PATH="$venv/lib" LAMMPS_PLUGIN_PATH="$2" "$venv/bin/mpirun" -np 2 \
      "$site/lammps/lmp" -in first20k.in -log "log.$1" -screen none > /dev/null 2>&1)
  echo "$1 Bond $(awk '$1 == "Bond" {print $5}' "$work/$3/log.$1") s, loop $(awk '/^Loop time/ {print $4}' "$work/$3/log.$1") s"
}
for r in $(seq "$rounds"); do
  run "before_plastic_$r" "$before" plastic
  run "after_plastic_$r" "$after" plastic
  run "after_elastic_$r" "$after" elastic
done
