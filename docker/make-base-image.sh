#!/usr/bin/env bash
# Builds a stand-in for the official debian:bookworm-slim image with debootstrap and imports it
# under that tag, so docker/Dockerfile builds where base images cannot be pulled (offline CI,
# air-gapped mills). Packages come from the host's own Debian mirror (its apt sources), so the
# image sees the same package versions as the host.
#
#   docker/make-base-image.sh            build and import unless the tag already exists
#   docker/make-base-image.sh --force    rebuild and re-tag even if it exists
#   docker/make-base-image.sh --tag T    import under another tag (default debian:bookworm-slim)
#
# Needs root, debootstrap and a running Docker engine. Environment: CDLAB_DEBIAN_MIRROR and
# CDLAB_DEBIAN_SECURITY override the mirrors found in the apt sources.
set -euo pipefail

tag="debian:bookworm-slim"
force=0
while (($#)); do
  case "$1" in
    --force) force=1 ;;
    --tag) tag="$2"; shift ;;
    -h | --help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "make-base-image: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done

if ((force == 0)) && docker image inspect "$tag" >/dev/null 2>&1; then
  echo "make-base-image: $tag exists (use --force to rebuild)"
  exit 0
fi
command -v debootstrap >/dev/null || { echo "make-base-image: debootstrap is not installed" >&2; exit 1; }
[[ $(id -u) -eq 0 ]] || { echo "make-base-image: needs root (debootstrap)" >&2; exit 1; }

# The first URI of the host's apt sources for a given archive (one-line .list or deb822
# .sources). The archive is told apart by its path: ".../debian" or ".../debian-security".
find_mirror() {
  local suffix="$1" files=()
  [[ -f /etc/apt/sources.list ]] && files+=(/etc/apt/sources.list)
  for f in /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    [[ -f "$f" ]] && files+=("$f")
  done
  ((${#files[@]})) || return 0
  {
    # one-line form: deb [options] URI suite components
    grep -h -E '^[[:space:]]*deb[[:space:]]' "${files[@]}" | sed -E 's/\[[^]]*\]//' |
      awk '{print $2}'
    # deb822 form: URIs: A B ...
    grep -h -E '^[[:space:]]*URIs:' "${files[@]}" | sed -E 's/^[[:space:]]*URIs:[[:space:]]*//' |
      tr ' ' '\n'
  } | sed -E 's#/+$##' | grep -E "/${suffix}\$" | head -n1 || true
}

mirror="${CDLAB_DEBIAN_MIRROR:-$(find_mirror debian)}"
mirror="${mirror:-http://deb.debian.org/debian}"
security="${CDLAB_DEBIAN_SECURITY:-$(find_mirror debian-security)}"
security="${security:-http://deb.debian.org/debian-security}"
echo "make-base-image: mirror $mirror, security $security"

root="$(mktemp -d /tmp/cdlab-rootfs.XXXXXX)"
trap 'rm -rf "$root"' EXIT
start=$(date +%s)
debootstrap --variant=minbase bookworm "$root" "$mirror"

# What the official slim image does: no docs, man pages or locales; apt cleans its cache.
mkdir -p "$root/etc/dpkg/dpkg.cfg.d" "$root/etc/apt/apt.conf.d"
cat >"$root/etc/dpkg/dpkg.cfg.d/docker" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
EOF
cat >"$root/etc/apt/apt.conf.d/docker-clean" <<'EOF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
EOF
echo 'Acquire::Languages "none";' >"$root/etc/apt/apt.conf.d/docker-no-languages"
rm -f "$root/etc/apt/sources.list"
cat >"$root/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
rm -rf "$root"/usr/share/doc/* "$root"/usr/share/man/* "$root"/usr/share/info/* \
  "$root"/var/cache/apt/*.bin "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/* \
  "$root"/var/log/*.log "$root"/var/log/apt/* "$root"/tmp/*
find "$root/usr/share/locale" -mindepth 1 -maxdepth 1 ! -name locale.alias -exec rm -rf {} +
# The container supplies these at run time.
: >"$root/etc/hostname"
: >"$root/etc/resolv.conf"

tar --numeric-owner --xattrs -C "$root" -c . |
  docker import --change 'CMD ["bash"]' --message "cdlab: debootstrap --variant=minbase bookworm from $mirror" - "$tag"
echo "make-base-image: imported $tag in $(($(date +%s) - start)) s"
docker image ls "$tag"
