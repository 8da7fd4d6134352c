#!/usr/bin/env bash
# Install cdmelt as the README says into a fresh environment that already holds PyPI's `toolkit` and
# `validation` (top-level names cdmelt's folders would have taken), then show all three import and work.
# Needs PyPI. PyPI's toolkit 0.0.3 ships only a wheel tagged py2 and an sdist that does not build
# (its setup.py reads a requirements.txt the sdist lacks), so the wheel is installed under a py3 tag;
# its code imports on Python 3.
# Usage: bash tools/check_coexistence.sh [WORKDIR]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
WORK="${1:-$(mktemp -d)}"
mkdir -p "$WORK" && cd "$WORK"
python3 -m venv env
WHEEL_URL="https://files.pythonhosted.org/packages/8e/de/7c034ad312905b33f7fc3a9bcc3da855fb589541f7ae7dcd6d50f8053b8b/toolkit-0.0.3-py2-none-any.whl"
curl -sSfo toolkit-0.0.3-py3-none-any.whl "$WHEEL_URL"
echo "2069a862891958d1b832c3a62b9d24e131bcf3c48fbba9c1a17eb0154c19f8ed  toolkit-0.0.3-py3-none-any.whl" | sha256sum -c -
env/bin/pip install -q ./toolkit-0.0.3-py3-none-any.whl validation==0.8.3
(cd "$ROOT" && "$WORK/env/bin/pip" install -q -e .)
env/bin/python - <<'PY'
import toolkit, toolkit.utils, validation, validation.number
assert toolkit.utils.md5(b"abc") == "900150983cd24fb0d6963f7d28e17f72"
assert "site-packages" in toolkit.__file__ and "site-packages" in validation.__file__
import cdmelt, cdmelt.toolkit, cdmelt.validation
assert "site-packages" not in cdmelt.toolkit.__file__
print("PyPI toolkit   :", toolkit.__file__)
print("PyPI validation:", validation.__file__)
print("cdmelt.toolkit :", cdmelt.toolkit.__file__)
PY
NUMBA_CACHE_DIR="$WORK/numba" env/bin/cdmelt run "$ROOT/validation/cases/single_ice_sphere.toml" --model lumped \
    --out "$WORK/ice" --quiet
env/bin/python -c "import json; print('ice sphere melted in', json.load(open('$WORK/ice/summary.json'))['metrics']['ice']['t_removed_s'], 's')"
env/bin/pip list 2>/dev/null | grep -iE '^(toolkit|validation|cdmelt) '
echo "coexistence: OK"
