# cdlab spread over several hosts: the same image, host networking (DDS must advertise the
# host's own address, which a container behind a bridge's NAT cannot), and one profile per part
# so each host starts only its share. Standalone file (not an override of compose.yaml).
#
#   host A:  docker-compose -f docker/compose.hosts.yaml --profile plant up
#   host B:  docker-compose -f docker/compose.hosts.yaml --profile controllers up
#   either:  docker-compose -f docker/compose.hosts.yaml --profile orchestrator up \
#              --exit-code-from orchestrator
#
# Profiles: plant; controllers (identifier, svd, qpf, loopshaping); identifier; svd; qpf;
# loopshaping; orchestrator.
# Every host sets the same domain, partition and peer list (e.g. in docker/.env):
#   CDLAB_DDS_INTERFACE  this host's interface name or address facing the others (required)
#   CDLAB_DDS_PEERS      addresses of all hosts taking part, spaces or commas (required)
#   CDLAB_DDS_MULTICAST  1: multicast discovery instead of (or besides) the peers
#   CDLAB_DDS_CONFIG     a complete Cyclone XML instead (file:// path inside the container)
#   CDLAB_DOMAIN         DDS domain id (default 0); CDLAB_PARTITION (default cdlab)
#   CDLAB_SCENARIO, CDLAB_SEED, CDLAB_RUNS_DIR, CDLAB_UID, CDLAB_GID, CDLAB_IMAGE: as in
#                        compose.yaml
# Open UDP 7400 + 250 * domain and up (Cyclone's port mapping) between the hosts.
version: "3.8"

x-node: &node
  image: ${CDLAB_IMAGE:-cdlab:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
  init: true
  network_mode: host
  stop_grace_period: 5s
  environment:
    CDLAB_DDS_INTERFACE: ${CDLAB_DDS_INTERFACE:?set CDLAB_DDS_INTERFACE to this host's interface or address}
    CDLAB_DDS_PEERS: ${CDLAB_DDS_PEERS:-}
    CDLAB_DDS_MULTICAST: ${CDLAB_DDS_MULTICAST:-0}
    CDLAB_DDS_CONFIG: ${CDLAB_DDS_CONFIG:-}
    CDLAB_DOMAIN: ${CDLAB_DOMAIN:-0}
    CDLAB_PARTITION: ${CDLAB_PARTITION:-cdlab}

services:
  plant:
    <<: *node
    profiles: [plant]
    command: ["cdlab-env", "cdlab-plant"]
  identifier:
    <<: *node
    profiles: [controllers, identifier]
    command: ["cdlab-env", "cdlab-identifier"]
  svd:
    <<: *node
    profiles: [controllers, svd]
    command: ["cdlab-env", "cdlab-controller", "--controller", "svd", "--id", "svd", "--strength", "20"]
  qpf:
    <<: *node
    profiles: [controllers, qpf]
    command: ["cdlab-env", "cdlab-controller", "--controller", "qpf", "--id", "qpf"]
  loopshaping:
    <<: *node
    profiles: [controllers, loopshaping]
    command: ["cdlab-env", "cdlab-controller", "--controller", "loopshaping", "--id", "loopshaping"]
  orchestrator:
    <<: *node
    profiles: [orchestrator]
    command:
      - cdlab-env
      - cdlab
      - run
      - ${CDLAB_SCENARIO:-paper-5x5}
      - --attach
      - --seed
      - "${CDLAB_SEED:-1}"
      - --out
      - /runs/${CDLAB_SCENARIO:-paper-5x5}
    user: "${CDLAB_UID:-10001}:${CDLAB_GID:-10001}"
    volumes:
      - ${CDLAB_RUNS_DIR:-../runs}:/runs
