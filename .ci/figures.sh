#!/usr/bin/env bash
# Re-runs the soccer figures that docs/teams.md reports, in release, and prints them as the
# table rows that page uses: run it after any change to the world, the simulator's defaults or
# a team. Usage: bash .ci/figures.sh [GAMES] [KICKS] (defaults 200 and 100; CHALLENGE_SEEDS=N
# for the challenges, default 50). Extra arguments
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
    echo "| \`$(echo "nbh $command $extra" | sed 's/ *$//')\` | $out |"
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
# The tactics head to head against the same players without them: 3 v 3 (a goalie and two field
# players) and 2 v 2 with two field players, and both again with 30 % of the team messages lost.
row "tournament --home nimbro --away nimbro+solo --players 3 --games $games" tournament --home nimbro --away nimbro+solo --players 3 --games "$games"
row "tournament --home nimbro+field --away nimbro+solo+field --games $games" tournament --home nimbro+field --away nimbro+solo+field --games "$games"
row "tournament --home nimbro --away nimbro+solo --players 3 --config sim/configs/loss30.toml --games $games" tournament --home nimbro --away nimbro+solo --players 3 --config sim/configs/loss30.toml --games "$games"
row "tournament --home nimbro+field --away nimbro+solo+field --config sim/configs/loss30.toml --games $games" tournament --home nimbro+field --away nimbro+solo+field --config sim/configs/loss30.toml --games "$games"
for seed in 1 1000 5000; do
    row "penalty --home nimbro --away osaka --kicks $kicks --seed $seed" penalty --home nimbro --away osaka --kicks "$kicks" --seed "$seed"
done
# The challenges take no vision or bus arguments: each over seeds 1..CHALLENGE_SEEDS (default
# 50), as the success rate and the median time of the successes.
seeds=${CHALLENGE_SEEDS:-50}
for challenge in obstacles slalom passing; do
    times=()
    for seed in $(seq 1 "$seeds"); do
        line=$("$nbh" challenge "$challenge" --seed "$seed" 2>/dev/null | tail -n 1)
        if [[ $line =~ success\ in\ ([0-9.]+)\ s ]]; then
            times+=("${BASH_REMATCH[1]}")
        fi
    done
    median=$(printf '%s\n' "${times[@]}" | sed '/^$/d' | sort -n | awk '{v[NR] = $1} END {if (NR % 2) print v[(NR + 1) / 2]; else if (NR > 0) printf "%.2f\n", (v[NR / 2] + v[NR / 2 + 1]) / 2}')
    result="${#times[@]} of $seeds succeeded"
    [[ -n $median ]] && result="$result; median time of the successes $median s"
    echo "| \`nbh challenge $challenge --seed 1..$seeds\` | $result |"
done
