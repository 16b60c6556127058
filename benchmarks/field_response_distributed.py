"""Issue 14's field-response targets (``params.FIELD_RESPONSE``) on the distributed string and, on the
same grid, the lumped one: the critical table speed from rest and from a kicked steady start per length
and WOB (the grid of benchmarks/field_response.py: 1000-7000 m x 20-70 kN x 20-200 rpm, 300 s runs), whether
it rises with WOB and does not fall with length, and the depth of cut's bound in stick-slip
(``drill_env.paper.distributed_study.field_targets``, ``depth_of_cut``).

    python benchmarks/field_response_distributed.py              # writes benchmarks/field_response_distributed.json and .out.txt
    python benchmarks/field_response_distributed.py --from-json  # re-renders the .out.txt from the committed JSON

The paper report's "Distributed string model" section reads the JSON. Takes some minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence

from _common import recorded  # noqa: E402  (benchmarks/ is the script's folder)

from drill_env.io import write_text_atomic
from drill_env.paper import distributed_study as DS


def run_all() -> dict:
    """:func:`drill_env.paper.distributed_study.field_study` with its wall times (s), written to the JSON."""
    t0 = time.perf_counter()
    out = DS.field_study()
    out["wall_s"] = time.perf_counter() - t0
    out["written"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    out = json.loads(json.dumps(DS._sanitize(out)))
    write_text_atomic(DS.FIELD_JSON, json.dumps(out, indent=1) + "\n")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from-json", action="store_true", help="render the committed JSON again, run nothing")
    args = ap.parse_args(argv)
    out = DS.load_committed(DS.FIELD_JSON) if args.from_json else run_all()
    assert out is not None, f"no {DS.FIELD_JSON}"
    from drill_env.paper.distributed_section import doc_lines, field_lines  # imported last: the section as it is now

    with recorded(__file__):
        for model in ("lumped", "distributed"):
            print("\n".join(field_lines(out["field"][model])))
        print("\n".join(doc_lines(out["depth_of_cut"])))
        print(f"\n(wall time {out['wall_s']:.0f} s: field grid lumped {out['field']['lumped']['wall_s']:.0f} s, "
              f"distributed {out['field']['distributed']['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
