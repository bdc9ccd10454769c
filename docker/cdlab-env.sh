#!/bin/sh
# cdlab-env COMMAND [ARGS...]: runs a cdlab executable with the DDS network options taken from
# the environment, so one compose file serves a docker bridge and real hosts alike. The options
# are appended after ARGS (for `cdlab run` they are options of the subcommand).
#   CDLAB_DDS_CONFIG     complete Cyclone XML (file:// URI or XML); replaces the three below
#   CDLAB_DDS_INTERFACE  interface name or address (default eth0)
#   CDLAB_DDS_PEERS      unicast discovery peers, separated by spaces or commas
#   CDLAB_DDS_MULTICAST  1: multicast discovery
#   CDLAB_DOMAIN, CDLAB_PARTITION   DDS domain id and partition (default: the executables')
set -eu
[ $# -ge 1 ] || { echo "usage: cdlab-env COMMAND [ARGS...]" >&2; exit 2; }
if [ -n "${CDLAB_DDS_CONFIG:-}" ]; then
  set -- "$@" --dds-config "$CDLAB_DDS_CONFIG"
else
  set -- "$@" --dds-interface "${CDLAB_DDS_INTERFACE:-eth0}"
  for peer in $(echo "${CDLAB_DDS_PEERS:-}" | tr ',' ' '); do
    set -- "$@" --dds-peer "$peer"
  done
  [ "${CDLAB_DDS_MULTICAST:-0}" = 1 ] && set -- "$@" --dds-multicast
fi
[ -n "${CDLAB_DOMAIN:-}" ] && set -- "$@" --domain "$CDLAB_DOMAIN"
[ -n "${CDLAB_PARTITION:-}" ] && set -- "$@" --partition "$CDLAB_PARTITION"
echo "cdlab-env: $*" >&2
exec "$@"
