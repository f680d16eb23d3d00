#!/usr/bin/env bash
# Seeds each fuzz target's corpus (fuzz/corpus/TARGET, not in git) with the real inputs it
# should start from: the repository's examples, the malformed-input corpus, and MissionLab's
# files read where they live (../shared/missionlab/), never copied into the repository.
set -euo pipefail
cd "$(dirname "$0")/.."
ml=../shared/missionlab
seed() { # TARGET FILE...
  local target=$1; shift
  mkdir -p "fuzz/corpus/$target"
  for f in "$@"; do [ -f "$f" ] && cp "$f" "fuzz/corpus/$target/seed-$(basename "$f")"; done
}
seed request_feature_data examples/*.feature.data crates/armada/tests/data/malformed/*.feature.data
seed documents examples/*.toml examples/*.feature.data examples/scenarios/*.toml \
  examples/scenarios/*.json crates/armada/tests/data/malformed/* cases/*.toml
seed cdl_import "$ml"/*.cdl
seed cbl_import "$ml"/*.cbl cases/*.toml
seed maps_and_scenarios "$ml"/*.ovl "$ml"/mine_land.txt examples/scenarios/*.toml
seed cnp_bids_csv examples/bids.csv crates/armada/tests/data/allocate/*
mkdir -p fuzz/corpus/cnp_decode fuzz/corpus/cnp_machines fuzz/corpus/net_wire
echo "seeded: $(for d in fuzz/corpus/*; do printf '%s (%s) ' "$(basename "$d")" "$(ls "$d" | wc -l)"; done)"
