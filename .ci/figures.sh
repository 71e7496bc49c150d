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
row() {
    local command=$1
    shift
    local out
    # shellcheck disable=SC2086
    out=$("$nbh" "$@" $extra 2>&1 | tail -n 6 | tr '\n' ' ' | sed 's/  */ /g')
    echo "| \`nbh $command $extra\` | $out |"
}
echo "| command | result |"
echo "|---|---|"
row "tournament --home nimbro --away chaser --games $games" tournament --home nimbro --away chaser --games "$games"
row "tournament --home nimbro --away osaka --games $games" tournament --home nimbro --away osaka --games "$games"
row "tournament --home osaka --away chaser --games $games" tournament --home osaka --away chaser --games "$games"
row "tournament --home nimbro --away nimbro --games $games" tournament --home nimbro --away nimbro --games "$games"
for seed in 1 1000 5000; do
    row "penalty --home nimbro --away osaka --kicks $kicks --seed $seed" penalty --home nimbro --away osaka --kicks "$kicks" --seed "$seed"
done
