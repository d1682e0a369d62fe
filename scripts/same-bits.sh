#!/usr/bin/env bash
# Same bits before and after an engine change: run short cases with two sablier binaries and compare
# every output byte for byte (discharge.csv, energy.csv, walls.csv, every snapshot; summary.csv less
# its timing rows). The checkpoints are compared too when both binaries write the same format
# version (pass --checkpoints); two checkpoints whose state is the same and whose scene text differs
# are reported as such (scripts/checkpoint-state.py).
#   scripts/same-bits.sh OLD_BINARY NEW_BINARY [--checkpoints]
# Cases: the small hopper with the thesis law (Gear-5 and Verlet) and the LIGGGHTS law (Gear-5 and
# Verlet), the thesis law with the contact-point spring, the dimer clump hopper, the silo, and rolling
# resistance (EPSD with the thesis law, CDT with LIGGGHTS'), each settled briefly and discharged for 0.05 s;
# and the reinsertion every 5 ms (each placement rule, and the clumps), whose grains must then be reinserted.
set -euo pipefail
old=$1; new=$2; cps=${3:-}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
short="--set fill.settle_max_time=0.05 --set discharge.duration=0.05 --set discharge.transient=0.01 --quiet --threads 2"
cases=(
  "thesis_gear5|--set model.kind=thesis --set integration.integrator=gear5"
  "thesis_verlet|--set model.kind=thesis --set integration.integrator=verlet"
  "liggghts_gear5|--set model.kind=liggghts --set integration.integrator=gear5"
  "liggghts_verlet|--set model.kind=liggghts --set integration.integrator=verlet"
  "thesis_contact_point|--set model.spring=contact_point --set integration.integrator=verlet"
  "clumps|$root/scenes/dimer_hopper.toml --set grains.count=300"
  "silo|$root/scenes/silo.toml --set grains.count=1000"
  "thesis_epsd|--set rolling.model=epsd --set rolling.mu=0.1 --set integration.integrator=verlet"
  "liggghts_cdt|--set model.kind=liggghts --set rolling.model=cdt --set rolling.mu=0.1 --set integration.integrator=verlet"
  "reinsert_column_top|--set discharge.reinsert_interval=0.005 --set integration.integrator=verlet"
  "reinsert_surface_area|--set discharge.reinsert_interval=0.005 --set discharge.reinsert_at=surface_area"
  "reinsert_drop|--set discharge.reinsert_interval=0.005 --set discharge.reinsert_at=drop --set integration.integrator=verlet"
  "reinsert_clumps|$root/scenes/dimer_hopper.toml --set grains.count=300 --set discharge.reinsert_interval=0.005"
)
fail=0
for c in "${cases[@]}"; do
  name=${c%%|*}; args=${c#*|}
  scene=""; case $args in /*) scene=${args%% *}; args=${args#* };; esac
  for b in old new; do
    bin=$old; [ $b = new ] && bin=$new
    # shellcheck disable=SC2086
    "$bin" run $scene $args $short --out "$work/$name-$b" > /dev/null
  done
  for f in discharge.csv energy.csv walls.csv; do
    cmp -s "$work/$name-old/$f" "$work/$name-new/$f" || { echo "$name: $f differs"; fail=1; }
  done
  grep -v -E '^(wall_time|steps_per_second|grain_steps_per_second|peak_memory),' "$work/$name-old/summary.csv" > "$work/s-old"
  grep -v -E '^(wall_time|steps_per_second|grain_steps_per_second|peak_memory),' "$work/$name-new/summary.csv" > "$work/s-new"
  cmp -s "$work/s-old" "$work/s-new" || { echo "$name: summary.csv differs"; fail=1; }
  if ! diff -q <(cd "$work/$name-old/snapshots" && md5sum ./*) <(cd "$work/$name-new/snapshots" && md5sum ./*) > /dev/null; then
    echo "$name: snapshots differ"; fail=1
  fi
  if [ "$cps" = --checkpoints ]; then
    if ! cmp -s "$work/$name-old/checkpoint.bin" "$work/$name-new/checkpoint.bin"; then
      # The payload holds the scene as TOML text: the state may be the same with the text changed
      # (a key's spelling, keys of another law no longer written). Compare the rest apart.
      if python3 "$root/scripts/checkpoint-state.py" "$work/$name-old/checkpoint.bin" "$work/$name-new/checkpoint.bin"; then
        echo "$name: checkpoint.bin: the same state, its scene text differs"
      else
        echo "$name: checkpoint.bin differs"; fail=1
      fi
    fi
  fi
  case $name in reinsert_*)
    n=$(awk -F, '$1 == "grains_reinserted" { print $2 + 0 }' "$work/$name-new/summary.csv")
    awk -v n="$n" 'BEGIN { exit !(n > 0) }' || { echo "$name: no grain reinserted, the case tests nothing"; fail=1; }
    ;;
  esac
  [ $fail = 0 ] && echo "$name: same bits ($(awk -F, '$1 == "grains_reinserted" { print $2 + 0 }' "$work/$name-new/summary.csv") reinserted)"
done
rm -rf "$work"
exit $fail
