#!/usr/bin/env bash
# `dvc repro`, target by target, every output line timestamped (UTC), each target pushed
# to the default DVC remote when it is done, where one is set: the run that made the
# committed dvc.lock. A run cut short resumes where it stopped: DVC skips what its lock
# holds, a training resumes from its newest checkpoint, and `dvc pull` restores pushed
# targets on another machine. `benchmarks/full_run_times.py` reads the log for each stage's
# wall time (a "heartbeat" line each minute dates the end of a run cut short).
#
#   benchmarks/repro_timed.sh > run.log 2>&1          # every target of dvc.yaml, in order
#   TARGETS="train@sparsepilot eval@cross-city" benchmarks/repro_timed.sh > run.log 2>&1
set -uo pipefail
cd "$(dirname "$0")/.."
TARGETS=${TARGETS:-"train@sparsepilot train@sparsepilot-random train@raw-sac eval@cross-city
table eval@horizon eval@motivation eval@budget eval@robustness theory perfect-information
belief-value-models belief-value belief-value-summary eval@fidelity figures
report"}
stamp() { while IFS= read -r line; do printf '%s %s\n' "$(date -u +%FT%TZ)" "$line"; done; }
{
  echo "driver start"
  # A run killed mid-stage logs nothing more; a line a minute bounds when it ended.
  while sleep 60; do echo "heartbeat"; done &
  trap 'kill $! 2>/dev/null' EXIT
  for target in $TARGETS; do
    echo "target $target"
    dvc repro "$target" 2>&1 || { echo "FAILED $target"; exit 1; }
    echo "done $target"
    if dvc remote default >/dev/null 2>&1; then dvc push "$target" 2>&1 | tail -1; fi
  done
  dvc repro 2>&1 && echo "all done"
} | stamp
