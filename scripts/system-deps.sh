#!/usr/bin/env bash
# System packages the tool uses beyond Python wheels: Graphviz's `dot` (scene-graph drawings) and
# Debian's Chromium (the browser tests of `rs2v app`, driven by Playwright).
# Installs them with apt-get when missing and we are root; otherwise says what to install.
set -euo pipefail
missing=()
command -v dot >/dev/null 2>&1 || missing+=(graphviz)
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing system packages: ${missing[*]}"
  apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
else
  echo "warning: missing system packages: ${missing[*]} (install them with your package manager);" \
       "graph drawing falls back to matplotlib; the browser tests are skipped without chromium" >&2
fi
