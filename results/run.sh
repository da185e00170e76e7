#!/bin/bash
# Starts, continues and collects the long runs of a runs list (default: the study's,
# results/paper/runs.txt; another with LIST=), JOBS at a time (default 2; each at its own --threads,
# one in the study's lists),
# checkpoints and snapshots in $RUNS/<name>/ outside the repository.
#
#   RUNS=/work/runs/paper results/run.sh            # from the repository root, after building
#   RUNS=/work/runs/paper results/run.sh --collect  # copy the runs' small files beside the list
#   LIST=results/validation/khan/runs.txt RUNS=/work/runs/khan results/run.sh
#
# A run with a summary.json (in $RUNS, or collected beside the list from the same command) is
# finished; one with a checkpoint.h5 continues from it (--restart,
# bit for bit as a straight run, with $RUNS/bin-<commit>/<program> if the run's start commit has
# its programs kept there); any other starts from its command. A session that ends kills the
# runs; the next one calls this again. --collect copies, per finished or partial run, command.txt
# (the command without --out), the commit and thread count, summary.json, timeseries.csv and the
# analysers' CSVs (COLLECT= overrides the list; a run shorter than 20 s gets a shorter one) into
# <the list's folder>/<name>/ (unless what is
# there reaches further), then writes sweep.csv and
# sweep_summary.json per medium with `sweep --collect` once all six points of a medium are there.
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
list=$(realpath "${LIST:-$root/results/paper/runs.txt}")
here=$(dirname "$list")  # runs are collected beside their list
bin=${BIN:-$root/build/examples}
runs=${RUNS:?set RUNS to a folder outside the repository, e.g. RUNS=/work/runs/paper}
jobs=${JOBS:-2}
# What --collect copies of a shorter run (--end-time below 20 s: a sweep point): not the mid-plane
# snapshots, the fluid-fluctuation map and the trajectories (the study draws those from the 20 s
# runs only), and every 5th Lacey sample, to keep twelve runs near the 20 MB of results/
# (SHORT_COLLECT= overrides); a 20 s run's files add those three (COLLECT= a shorter list for a
# list of many runs, for every run).
short_collect_files=${SHORT_COLLECT:-"summary.json timeseries.csv bed_height.csv force_balance.csv msd.csv lacey_5mm.csv
    lacey_7p5mm.csv lacey_10mm.csv radial_profile.csv axial_profile.csv species_layers.csv time_average.csv
    contact_force_pdf*.csv drag_force_pdf*.csv"}
collect_files=${COLLECT:-"$short_collect_files trajectories.csv fluid_velocity_fluctuation.csv mid_plane.csv"}
# The two per-sample files, decimated when copied (below), go with every run unless a COLLECT
# list is given, which takes them only if it names them.
if [ -z "${COLLECT:-}" ]; then
    short_collect_files="$short_collect_files coordination_number.csv pressure_drop.csv"
    collect_files="$collect_files coordination_number.csv pressure_drop.csv"
fi

lines() { grep -v '^#' "$list" | grep -v '^$'; }

end_time_of() { printf '%s\n' "$@" | awk 'prev == "--end-time" { print } { prev = $0 }'; }  # run args...

run_one() {  # name program args...
    local name=$1 program=$2
    shift 2
    local dir=$runs/$name end
    mkdir -p "$dir"
    end=$(end_time_of "$@")
    if [ -f "$dir/summary.json" ]; then
        echo "$name: finished"
        return 0
    fi
    # Finished on an earlier machine: its collected folder beside the list holds the summary of
    # this same command (a fresh machine would otherwise run it again from the start).
    if [ -f "$here/$name/summary.json" ] && [ "$(cat "$here/$name/command.txt" 2>/dev/null)" = "$program $*" ]; then
        echo "$name: finished (collected in $here/$name)"
        return 0
    fi
    echo "$program $*" > "$dir/command.txt"
    if [ -f "$dir/checkpoint.h5" ]; then
        # A run continues with the programs of the commit it started at when they are kept in
        # $RUNS/bin-<commit>/ (results/README.md says when that matters), else with $BIN's.
        local exe=$bin/$program commit
        commit=$(cat "$dir/commit.txt" 2>/dev/null)
        [ -n "$commit" ] && [ -x "$runs/bin-${commit:0:7}/$program" ] && exe=$runs/bin-${commit:0:7}/$program
        echo "$name: continuing from its checkpoint to $end s with $exe"
        "$exe" --restart "$dir/checkpoint.h5" --end-time "$end" >> "$dir/log.txt" 2>&1  # its own --threads
    else
        # commit.txt names the commit the run starts at: the programs must be built from it, so a
        # build older than the last commit is refused (rebuild it, or set BIN to a current one).
        local head_time bin_time
        head_time=$(cd "$root" && git log -1 --format=%ct)
        bin_time=$(stat -c %Y "$bin/$program" 2>/dev/null || echo 0)
        if [ "$bin_time" -lt "$head_time" ]; then
            echo "$name: not started: $bin/$program is older than the last commit; rebuild it first" \
                 "(cmake --build build -j2 --target $program), since commit.txt would name a commit it was not built from"
            return 1
        fi
        echo "$name: starting"
        (cd "$root" && git rev-parse HEAD) > "$dir/commit.txt"
        "$bin/$program" "$@" --out "$dir" > "$dir/log.txt" 2>&1
    fi
    echo "$name: exit code $?"
}

collect() {
    local name program rest dir dest
    while read -r name program rest; do
        dir=$runs/$name
        dest=$here/$name
        [ -f "$dir/timeseries.csv" ] || continue
        # A run started again on a fresh machine is behind the files collected from its earlier
        # start until it passes them: those are kept until then (commit.txt says which start
        # they are from).
        if [ -f "$dest/timeseries.csv" ]; then
            local had now
            had=$(tail -n 1 "$dest/timeseries.csv" | cut -d, -f1)
            now=$(tail -n 1 "$dir/timeseries.csv" | cut -d, -f1)
            if awk -v a="$had" -v b="$now" 'BEGIN { exit !(a + 0 > b + 0) }'; then
                echo "kept $name: collected to $had s, the run in $runs is at $now s"
                continue
            fi
        fi
        mkdir -p "$dest"
        echo "$program $rest" > "$dest/command.txt"
        cp "$dir/commit.txt" "$dest/" 2>/dev/null
        # The thread count the run was started at, from its resolved case (command.txt may leave
        # it to a case file).
        awk -F' *= *' '$1 == "threads" { print $2 }' "$dir/case.toml" > "$dest/threads.txt" 2>/dev/null
        local files=$collect_files short=0
        # shellcheck disable=SC2086
        if [ -z "${COLLECT:-}" ] && awk -v e="$(end_time_of $rest)" 'BEGIN { exit !(e != "" && e + 0 < 20) }'; then
            files=$short_collect_files
            short=1
        fi
        for f in $files; do
            for g in "$dir"/$f; do
                [ -f "$g" ] || continue
                case "$short:${g##*/}" in
                    1:lacey_*.csv) awk 'NR == 1 || NR % 5 == 2' "$g" > "$dest/${g##*/}" ;;  # every 5th sample
                    # The coordination-number PDFs of every sample: those every 0.1 s and at the
                    # study's PDF instants (0, 2, 2.2, 16.8 s) only, to keep results/ small.
                    *:coordination_number.csv) awk -F, 'NR == 1 { print; next }
                        { c = $1 * 100; k = int(c + 0.5); if (k % 10 == 0 || k == 220 || k == 1680) print }' \
                        "$g" > "$dest/${g##*/}" ;;
                    # Every coupling step: decimated to every 10th row (the header kept).
                    *:pressure_drop.csv) awk 'NR == 1 || NR % 10 == 2' "$g" > "$dest/${g##*/}" ;;
                    *) cp "$g" "$dest/" ;;
                esac
            done
        done
        echo "collected $name"
    done < <(lines)
    for medium in water air; do
        local all=1
        for x in 0p5 1 1p5 2 2p5 3; do [ -f "$here/$medium/${medium}_$x/summary.json" ] || all=0; done
        [ "$all" = 1 ] && "$bin/sweep" --collect --medium "$medium" --out "$here/$medium"
    done
}

if [ "${1:-}" = "--collect" ]; then
    collect
    exit 0
fi
while read -r name program rest; do
    # shellcheck disable=SC2086
    run_one "$name" "$program" $rest &
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
done < <(lines)
wait
