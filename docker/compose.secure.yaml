# The testbed of compose.yaml with DDS Security (docs/SECURITY.md): an override file, used
# together with compose.yaml. Each service mounts, read-only, the three shared files and its
# own role's folder of a `cdlab security init` directory; the CA keys (DIR/ca/) are not mounted.
#
#   build/bin/cdlab security init security          # once, in the repository (or anywhere)
#   export CDLAB_UID=$(id -u) CDLAB_GID=$(id -g)     # the keys are 0600: run as their owner
#   (as root, leave CDLAB_UID unset and chown -R 10001:10001 the four role folders instead)
#   docker-compose -f docker/compose.yaml -f docker/compose.secure.yaml up \
#     --abort-on-container-exit --exit-code-from orchestrator
#
# Settings: those of compose.yaml, and
#   CDLAB_SECURITY_DIR  host folder made by `cdlab security init` (default ../security,
#                       relative to this folder)
version: "3.8"

x-user: &user "${CDLAB_UID:-10001}:${CDLAB_GID:-10001}"

services:
  plant:
    user: *user
    command: ["cdlab-env", "cdlab-plant", "--security", "/security"]
    volumes:
      - ${CDLAB_SECURITY_DIR:-../security}/identity_ca.pem:/security/identity_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/permissions_ca.pem:/security/permissions_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/governance.p7s:/security/governance.p7s:ro
      - ${CDLAB_SECURITY_DIR:-../security}/plant:/security/plant:ro
  identifier:
    user: *user
    command: ["cdlab-env", "cdlab-identifier", "--security", "/security"]
    volumes:
      - ${CDLAB_SECURITY_DIR:-../security}/identity_ca.pem:/security/identity_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/permissions_ca.pem:/security/permissions_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/governance.p7s:/security/governance.p7s:ro
      - ${CDLAB_SECURITY_DIR:-../security}/identifier:/security/identifier:ro
  svd:
    user: *user
    command: ["cdlab-env", "cdlab-controller", "--controller", "svd", "--id", "svd", "--strength", "20",
              "--security", "/security"]
    volumes: &controller-files
      - ${CDLAB_SECURITY_DIR:-../security}/identity_ca.pem:/security/identity_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/permissions_ca.pem:/security/permissions_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/governance.p7s:/security/governance.p7s:ro
      - ${CDLAB_SECURITY_DIR:-../security}/controller:/security/controller:ro
  qpf:
    user: *user
    command: ["cdlab-env", "cdlab-controller", "--controller", "qpf", "--id", "qpf",
              "--security", "/security"]
    volumes: *controller-files
  loopshaping:
    user: *user
    command: ["cdlab-env", "cdlab-controller", "--controller", "loopshaping", "--id", "loopshaping",
              "--security", "/security"]
    volumes: *controller-files
  orchestrator:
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
      - --security
      - /security
    volumes:
      - ${CDLAB_RUNS_DIR:-../runs}:/runs
      - ${CDLAB_SECURITY_DIR:-../security}/identity_ca.pem:/security/identity_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/permissions_ca.pem:/security/permissions_ca.pem:ro
      - ${CDLAB_SECURITY_DIR:-../security}/governance.p7s:/security/governance.p7s:ro
      - ${CDLAB_SECURITY_DIR:-../security}/orchestrator:/security/orchestrator:ro
