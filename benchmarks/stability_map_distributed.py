"""The stability map of the distributed string (``string_model="distributed"``, docs/model.md Section 13)
beside the lumped model's on the paper report's grid (``dynamics.map_config()``: 1000-7000 m x 10-200 rpm
x 10-70 kN, 1000 s runs from rest and from a kicked steady start; ``drill_env.paper.distributed_study.full_study``).
The field-response targets on both models: benchmarks/field_response_distributed.py.

    python benchmarks/stability_map_distributed.py              # writes benchmarks/stability_map_distributed.json and .out.txt
    python benchmarks/stability_map_distributed.py --from-json  # re-renders the .out.txt from the committed JSON

The paper report's "Distributed string model" section reads the JSON (the full map is too slow for every
report: about half an hour or more on 2 shared cores). The .out.txt is the section's map part as this run renders it.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence

from _common import recorded  # noqa: E402  (benchmarks/ is the script's folder)

from drill_env import dynamics as D
from drill_env.io import write_text_atomic
from drill_env.paper import distributed_study as DS


def _write(full: dict) -> None:
    """Write the JSON atomically (after every stage, so that a stopped run keeps what it finished)."""
    full["written"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    write_text_atomic(DS.MAP_JSON, json.dumps(DS._sanitize(full), indent=1) + "\n")


def run_all() -> dict:
    """The paired full maps (:func:`drill_env.paper.distributed_study.full_study`), map by map, the JSON
    written after each."""
    full: dict = {"maps": {}}
    for model in ("lumped", "distributed"):
        t = time.perf_counter()
        full["maps"][model] = D.stability_map(D.map_config(), {"string_model": model})
        full["maps"][model]["wall_s"] = time.perf_counter() - t
        print(f"{model} map: {full['maps'][model]['wall_s']:.0f} s", flush=True)
        _write(full)
    return full


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from-json", action="store_true", help="render the committed JSON again, run nothing")
    args = ap.parse_args(argv)
    if args.from_json:
        full = DS.load_committed()
        assert full is not None, f"no {DS.MAP_JSON}"
    else:
        full = json.loads(json.dumps(DS._sanitize(run_all())))
    from drill_env.paper.distributed_section import map_lines  # imported last: the section as it is now
    with recorded(__file__):
        print("\n".join(map_lines(full["maps"])))
        print(f"\n(wall time: lumped map {full['maps']['lumped']['wall_s']:.0f} s, "
              f"distributed map {full['maps']['distributed']['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
