#!/usr/bin/env bash
# Our DMPs and PyPI movement_primitives side by side: learn + reproduce of the KIT walk's 44
# joints in one run (primitives/benches/dmp.rs; the peer is tools/dmp_peer.py --repeat).
#
#   benches/peers/dmp.sh
#
# Needs ../shared beside the repo; installs movement_primitives into .ci/venv on first use.
set -euo pipefail
cd "$(dirname "$0")/../.."

venv=.ci/venv
[ -x $venv/bin/python ] || python3 -m venv $venv
$venv/bin/python -c "import movement_primitives" 2>/dev/null \
  || $venv/bin/python -m pip install --quiet --disable-pip-version-check \
    numpy==2.4.6 movement-primitives==0.9.1 pytransform3d==3.18.0 scipy==1.17.1 \
    matplotlib==3.11.2 lxml==6.2.1
MMM_PYTHON="${MMM_PYTHON:-$PWD/$venv/bin/python}" cargo bench -p mmm-primitives --bench dmp
