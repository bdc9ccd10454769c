#!/usr/bin/env bash
# Checks the dependency rules of docs/DESIGN.md §1 against the link closures CMake computed
# and the sources. Usage: check_dependencies.sh SOURCE_DIR LINK_CLOSURES_FILE
set -uo pipefail
SRC=${1:?}
CLOSURES=${2:?}
status=0
bad() { echo "architecture: $*" >&2; status=1; }

closure() { grep "^$1: " "$CLOSURES" | sed "s/^$1: //" | tr ';' ' '; }
for exe in cdlab-plant cdlab-identifier cdlab-controller cdlab_record cdlab_report cdlab_run_logic \
  cdlab_dashboard; do
  grep -q "^$exe: " "$CLOSURES" || bad "no link closure for $exe"
done
forbid() {  # forbid EXE LIB...
  local exe=$1; shift
  local deps=" $(closure "$exe") "
  for lib in "$@"; do
    [[ "$deps" == *" $lib "* ]] && bad "$exe links $lib"
  done
}
# The orchestrator's libraries (orchestrator/*/, docs/DESIGN.md "Layout") and the dashboard's
# server: no node links any of them.
orchestrator_libs="cdlab_process cdlab_record cdlab_report cdlab_run cdlab_remote cdlab_security
  cdlab_dashboard_server"
# shellcheck disable=SC2086
forbid cdlab-plant cdlab_experiment cdlab_identifier cdlab_identifier_setup cdlab_svd cdlab_qpf \
  cdlab_loopshaping cdlab_controllers cdlab_controller_sdk $orchestrator_libs
# shellcheck disable=SC2086
forbid cdlab-identifier cdlab_experiment cdlab_plant cdlab_plant_setup cdlab_svd cdlab_qpf \
  cdlab_loopshaping cdlab_controllers $orchestrator_libs
# shellcheck disable=SC2086
forbid cdlab-controller cdlab_experiment cdlab_plant cdlab_plant_setup cdlab_identifier \
  cdlab_identifier_setup $orchestrator_libs

# The run record, the report and the live run's decisions work on converted values (no DDS), so the in-process studies
# and the tests use them without a domain; the dashboard's model is pure (no DDS, no HTTP).
dds_libs="cdlab_dds cdlab_msg cdlab_msg_generated CycloneDDS::ddsc"
# shellcheck disable=SC2086
forbid cdlab_record $dds_libs
# shellcheck disable=SC2086
forbid cdlab_report $dds_libs
# The live run's decisions (orchestrator/run/logic) are plain classes; src/ is their DDS driver.
# shellcheck disable=SC2086
forbid cdlab_run_logic $dds_libs cdlab_run
# shellcheck disable=SC2086
forbid cdlab_dashboard $dds_libs PkgConfig::HTTPLIB

# ... nor do their sources include DDS headers.
for dir in orchestrator/record orchestrator/report orchestrator/run/logic dashboard/src dashboard/include; do
  if grep -rnE '#include [<"](dds/|cdlab/dds/|cdlab\.h)' "$SRC/$dir" >/dev/null; then
    bad "$dir includes DDS headers: $(grep -rlnE '#include [<"](dds/|cdlab/dds/|cdlab\.h)' "$SRC/$dir" | tr '\n' ' ')"
  fi
done

# No node source includes the experiment, and the plant node no controller or identifier.
for dir in plant/node identifier/node controller/node controller/sdk; do
  if grep -rn '#include "cdlab/experiment/' "$SRC/$dir" >/dev/null; then
    bad "$dir includes experiment/ headers: $(grep -rln '#include "cdlab/experiment/' "$SRC/$dir" | tr '\n' ' ')"
  fi
done
if grep -rnE '#include "cdlab/(svd|qpf|loopshaping|controllers|identifier)/' "$SRC/plant" >/dev/null; then
  bad "plant/ includes controller or identifier headers"
fi

# Nothing outside a controller's own folder and the registry names a shipped controller kind
# in code: the orchestrator, the nodes and the experiment work with any registered kind.
names='"(svd|qpf|loopshaping)"'
for dir in core config idl plant identifier controller/sdk controller/node experiment orchestrator; do
  # Comments may mention them (examples in documentation); code may not.
  hits=$(find "$SRC/$dir" \( -name '*.cpp' -o -name '*.hpp' \) -print0 2>/dev/null |
         xargs -0 -r awk -v re="$names" '{ code = $0; sub(/\/\/.*/, "", code); if (code ~ re) print FILENAME ":" FNR ": " $0 }')
  [[ -n "$hits" ]] && bad "a shipped controller kind is named in $dir:"$'\n'"$hits"
done

# Subcommands of `cdlab` are defined in orchestrator/cli/ only, one file each (CLI11's
# add_subcommand); nodes and libraries take options, not subcommands.
sub_hits=$(find "$SRC" \( -path "$SRC/build*" -o -path "$SRC/.git" -o -path "$SRC/orchestrator/cli" \) -prune -o \
             \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.cc' \) -print0 |
           xargs -0 -r awk '{ code = $0; sub(/\/\/.*/, "", code);
                              if (code ~ /add_subcommand[ ]*\(/) print FILENAME ":" FNR ": " $0 }')
[[ -n "$sub_hits" ]] && bad "a subcommand is defined outside orchestrator/cli/:"$'\n'"$sub_hits"

# Nothing runs a shell: child processes start from an argument vector (ChildProcess), so no
# scenario text, name or CLI value can become shell syntax. Comments may mention the calls.
shell_hits=$(find "$SRC" \( -path "$SRC/build*" -o -path "$SRC/.git" \) -prune -o \
               \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.cc' \) -print0 |
             xargs -0 -r awk '{ code = $0; sub(/\/\/.*/, "", code);
                                if (code ~ /(std::system|[^_a-zA-Z.>]system|popen|execl|execlp)[ ]*\(/) print FILENAME ":" FNR ": " $0 }')
[[ -n "$shell_hits" ]] && bad "a shell is started (use ChildProcess with an argument vector):"$'\n'"$shell_hits"

[[ $status -eq 0 ]] && echo "architecture: dependency rules hold"
exit $status
