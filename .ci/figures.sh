#!/usr/bin/env bash
# Re-runs the soccer figures that docs/teams.md reports, in release, and prints them as the
# table rows that page uses: run it after any change to the world, the simulator's defaults or
# a team. Usage: bash .ci/figures.sh [GAMES] [KICKS] (defaults 200 and 100). Extra arguments
# for every command (e.g. `--vision pixels`) go in NBH_FIGURE_ARGS.
set -euo pipefail
cd "$(dirname "$0")/.."
games=${1:-200}
kicks=${2:-100}
extra=${NBH_FIGURE_ARGS:-}
cargo build --release -q -p nbh
nbh=target/release/nbh
# One table row: the command and what it printed (a tournament's report without its first
# line; the last line of anything else), joined with `; `.
row() {
    local command=$1
    shift
    local out
    # shellcheck disable=SC2086
    out=$("$nbh" "$@" $extra 2>/dev/null)
    if [[ $1 == tournament ]]; then
        out=$(echo "$out" | sed 1d)
    else
        out=$(echo "$out" | tail -n 1)
    fi
    out=$(echo "$out" | sed 's/^ *//' | paste -sd ';' | sed 's/;/; /g; s/  */ /g')
    echo "| \`nbh $command $extra\` | $out |"
}
echo "| command | result |"
echo "|---|---|"
row "tournament --home nimbro --away chaser --games $games" tournament --home nimbro --away chaser --games "$games"
row "tournament --home nimbro --away osaka --games $games" tournament --home nimbro --away osaka --games "$games"
row "tournament --home osaka --away chaser --games $games" tournament --home osaka --away chaser --games "$games"
row "tournament --home nimbro --away nimbro --games $games" tournament --home nimbro --away nimbro --games "$games"
# The team level's worth: nimbro against osaka with it and with it switched off (`+solo`, the
# program's own variant), on the same seeds. `TEAM:mute` (its team messages never arrive) is the
# tournament's other variant.
row "tournament --home nimbro --away osaka --paired nimbro+solo --games $games" tournament --home nimbro --away osaka --paired nimbro+solo --games "$games"
for seed in 1 1000 5000; do
    row "penalty --home nimbro --away osaka --kicks $kicks --seed $seed" penalty --home nimbro --away osaka --kicks "$kicks" --seed "$seed"
done
# The challenges take no vision or bus arguments.
extra=""
for challenge in obstacles slalom passing; do
    for seed in 1 2 3; do
        row "challenge $challenge --seed $seed" challenge "$challenge" --seed "$seed"
    done
done
