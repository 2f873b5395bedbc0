"""Prints the tracking RMSE of the paper's two flights for seeds 0–4, every float in full
(``repr``), as one JSON line: run it with the wheel before a refactor and after, and compare
the two lines (``cmp``); a refactor that keeps the numbers leaves them identical to the bit.

    python scripts/fingerprint.py > before.json   # on the old build
    python scripts/fingerprint.py > after.json    # on the new one
    cmp before.json after.json
"""

from __future__ import annotations

import json

import cablelift


def main() -> None:
    out: dict[str, list[str]] = {}
    for name in ("circle", "lissajous"):
        for seed in range(5):
            summary = cablelift.fly(cablelift.load_config(name).with_overrides({"seed": seed}))
            out[f"{name}{seed}"] = [repr(v) for v in summary.rmse.values()]
    print(json.dumps(out, sort_keys=True))


if __name__ == "__main__":
    main()
