# The cdlab testbed in docker compose: one container per component on a private bridge network
# with fixed addresses, and the orchestrator running a scenario against them (--attach).
#
#   docker-compose -f docker/compose.yaml up --abort-on-container-exit --exit-code-from orchestrator
#
# runs paper-5x5 end to end and exits with the orchestrator's code (add `--profile dashboard`
# before `up` for the live page as well, below); the run folder lands in
# ${CDLAB_RUNS_DIR:-../runs}/<scenario> (relative paths are relative to this folder). DDS: each
# container uses its eth0 with unicast discovery to the fixed addresses of all six (no DNS, no
# multicast needed, and a peer that starts late is still found). See docker/README.md.
#
# Settings (environment or an .env file beside this one):
#   CDLAB_IMAGE       image to run (default cdlab:latest; `build` below makes it)
#   CDLAB_SCENARIO    shipped scenario name (default paper-5x5)
#   CDLAB_SEED        seed of the run (default 1, the shipped scenarios' own seed)
#   CDLAB_RUNS_DIR    host folder mounted at /runs (default ../runs, the repository's runs/)
#   CDLAB_UID, CDLAB_GID  user the orchestrator writes as (default 10001, the image's cdlab user;
#                     set them to $(id -u)/$(id -g) to own the run folder yourself)
#   CDLAB_DASHBOARD_PORT  host port (on 127.0.0.1) of the dashboard service (default 8080)
#   CDLAB_NET_PREFIX  first three octets of the private /24 the containers live on
#                     (default 172.30.85; change it if that subnet is taken on your host)
version: "3.8"

x-dds-env: &dds-env
  CDLAB_DDS_INTERFACE: eth0
  CDLAB_DDS_PEERS: >-
    ${CDLAB_NET_PREFIX:-172.30.85}.10 ${CDLAB_NET_PREFIX:-172.30.85}.11
    ${CDLAB_NET_PREFIX:-172.30.85}.12 ${CDLAB_NET_PREFIX:-172.30.85}.13
    ${CDLAB_NET_PREFIX:-172.30.85}.15
    ${CDLAB_NET_PREFIX:-172.30.85}.20

x-node: &node
  image: ${CDLAB_IMAGE:-cdlab:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
  init: true
  environment: *dds-env
  stop_grace_period: 5s

services:
  plant:
    <<: *node
    command: ["cdlab-env", "cdlab-plant"]
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.10"}
  identifier:
    <<: *node
    command: ["cdlab-env", "cdlab-identifier"]
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.11"}
  svd:
    <<: *node
    command: ["cdlab-env", "cdlab-controller", "--controller", "svd", "--id", "svd", "--strength", "20"]
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.12"}
  qpf:
    <<: *node
    command: ["cdlab-env", "cdlab-controller", "--controller", "qpf", "--id", "qpf"]
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.13"}
  loopshaping:
    <<: *node
    command: ["cdlab-env", "cdlab-controller", "--controller", "loopshaping", "--id", "loopshaping"]
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.15"}
  orchestrator:
    <<: *node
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
    depends_on: [plant, identifier, svd, qpf, loopshaping]
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.20"}
  # The live page of the run (`--profile dashboard`, docker-compose >= 1.28): published on the
  # host's loopback only. It listens beyond the container's loopback, so it requires the token
  # it prints: `docker-compose -f docker/compose.yaml logs dashboard` shows the URL; open it
  # with 127.0.0.1:${CDLAB_DASHBOARD_PORT:-8080} as the host.
  dashboard:
    <<: *node
    profiles: [dashboard]
    command: ["cdlab-env", "cdlab", "dashboard", "--listen", "0.0.0.0:8080"]
    ports:
      - "127.0.0.1:${CDLAB_DASHBOARD_PORT:-8080}:8080"
    networks:
      cdlab: {ipv4_address: "${CDLAB_NET_PREFIX:-172.30.85}.30"}

networks:
  cdlab:
    driver: bridge
    ipam:
      config:
        - subnet: ${CDLAB_NET_PREFIX:-172.30.85}.0/24
