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
seed server_bodies fuzz/seeds/server_bodies/*.json
# The server's hostile bodies (issue 24), made here rather than kept in git: CDL nested 2,000
# deep, a robot id of 70,000 characters, JSON nested 2,000 deep, malformed JSON. (The 3.9 MB
# task name is in crates/armada-server/tests/limits.rs only: a seed that large would slow
# every run.)
{
  printf '{"name": "deep.cdl", "document": "instBP $M from movement(\\n'
  for i in $(seq 0 1999); do printf 'a%d = B%d:DRIVE_W_SPIN(\\n' "$i" "$i"; done
  printf ')%.0s' $(seq 0 2000); printf ';\\n"}'
} > fuzz/corpus/server_bodies/seed-deep-cdl.json
printf '{"team": "[[robot]]\\nid = \\"%s\\"\\nvehicle = \\"USV\\"\\nposition = [1.0, 2.0]\\n"}' \
  "$(head -c 70000 /dev/zero | tr '\0' u)" > fuzz/corpus/server_bodies/seed-long-id.json
head -c 2000 /dev/zero | tr '\0' '[' > fuzz/corpus/server_bodies/seed-deep-json.json
printf '{"request": [1, 2,, }' > fuzz/corpus/server_bodies/seed-malformed.json
mkdir -p fuzz/corpus/cnp_decode fuzz/corpus/cnp_machines fuzz/corpus/net_wire
# The hostile inputs of issue 24 (crates/armada/tests/limits.rs holds each as a test): made
# here, not kept in git. repeat N TEXT prints TEXT N times.
repeat() { local i; for ((i = 0; i < $1; i++)); do printf '%s' "$2"; done; }
hostile=fuzz/corpus/documents
{ printf 'instBP $M from movement(\n'; for ((i = 0; i < 2000; i++)); do printf 'a%d = B%d:DRIVE_W_SPIN(\n' $i $i; done
  repeat 2001 ')'; printf ';\n'; } > fuzz/corpus/cdl_import/hostile-nested-2000.cdl
cp fuzz/corpus/cdl_import/hostile-nested-2000.cdl "$hostile/hostile-nested-2000.cdl"
{ printf '{"kind":"mission","x":'; repeat 5000 '['; repeat 5000 ']'; printf '}'; } > "$hostile/hostile-deep.json"
{ printf 'kind = "mission"\nx = '; repeat 5000 '['; repeat 5000 ']'; printf '\n'; } > "$hostile/hostile-deep.toml"
{ printf 'kind = "mission"\nname = "ring"\n[[robot]]\nid = "usv1"\n[robot.fsa]\nstart = "Start"\n'
  printf '[[robot.fsa.state]]\nid = "Start"\nbehavior = "StartSubMission"\nrun = "S0"\n'
  for ((i = 0; i < 300; i++)); do
    printf '[sub_fsa.S%d]\nstart = "A"\n[[sub_fsa.S%d.state]]\nid = "A"\nbehavior = "StartSubMission"\nrun = "S%d"\n' \
      $i $i $(((i + 1) % 300))
  done; } > "$hostile/hostile-ring.toml"
sed 's/name = "InterceptTask"/name = "'"$(repeat 70000 u)"'"/' examples/fig8.toml > "$hostile/hostile-long-name.toml"
printf '[[robot]]\nid = "%s"\nvehicle = "USV"\nposition = [1.0, 1.0]\n' "$(repeat 300 r)" > "$hostile/hostile-long-id.toml"
sed 's/^MaxVelocity = 5/MaxVelocity = -5/' examples/fig8.toml > "$hostile/hostile-max-velocity.toml"
repeat 100000 '[' > fuzz/corpus/request_feature_data/hostile-brackets.feature.data
printf 'kind = "scenario"\nversion = 1\nname = "tiny"\nmap = "sea-mines"\nteam = "t.toml"\nmission = "m.toml"\ntime_limit = 60.0\ndt = 1e-300\n' \
  > fuzz/corpus/maps_and_scenarios/hostile-tiny-dt.toml
{ for ((i = 0; i < 2000; i++)); do printf '0.5,0.25\n'; done; } > fuzz/corpus/cnp_bids_csv/hostile-long-thin.csv
echo "seeded: $(for d in fuzz/corpus/*; do printf '%s (%s) ' "$(basename "$d")" "$(ls "$d" | wc -l)"; done)"
