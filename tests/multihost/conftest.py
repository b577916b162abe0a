"""Multi-host tier: a team spread over test hosts (network namespaces and veth links this tier
makes and deletes itself, netns_lab.py), each host's part started with ``run --only``. Needs root;
skipped with the reason where namespaces cannot be made."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # netns_lab, hostkit
