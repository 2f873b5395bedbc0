"""Shared fixtures."""

from __future__ import annotations

import os

# A deliberate panic in the barrier self-test prints a backtrace when this is set; keep the log
# readable. (The barrier itself is what the test checks.)
os.environ.pop("RUST_BACKTRACE", None)
