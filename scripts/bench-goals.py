#!/usr/bin/env python3
"""Issue 27's goals from `tyndall bench` JSON files (docs/bench.md), as markdown.

usage: scripts/bench-goals.py BENCH.json [BENCH.json ...]

Per scene and size: every method's median frame (ms) and relative L1 against the
reference; ours is the fastest of full-no-iss, full-no-iss+reach and the downsampled
full-no-iss/2, /4, /2+refine, /4+refine and /4+refine+reach (those that ran) that stays within 1e-3
relative L1 and 0.5 % of pixels over 5 % (the goal's bar); against froxel-engine and
raymarch-half its speed-up (their ms / ours) and how many times more exact it is (their
rel L1 / ours); and full-no-iss / classic, ours / classic (and full / classic where
`full` ran). The
results of several files are merged (a later file's result of the same scene, size and
method wins).
"""
import json
import sys

OURS = ("full-no-iss", "full-no-iss+reach", "full-no-iss/2", "full-no-iss/4", "full-no-iss/2+refine",
        "full-no-iss/4+refine", "full-no-iss/4+refine+reach")
PEERS = ("froxel-engine", "raymarch-half")
COLUMNS = ("classic", "full-no-iss", "full-no-iss+reach", "full-no-iss/2", "full-no-iss/4", "full-no-iss/2+refine",
           "full-no-iss/4+refine", "full-no-iss/4+refine+reach", "full", "raymarch-half", "froxel-engine")


def main(paths):
    results, order = {}, []
    for p in paths:
        with open(p) as f:
            for r in json.load(f)["results"]:
                key = (r["scene"], r["width"], r["height"])
                if key not in results:
                    results[key] = {}
                    order.append(key)
                results[key][r["method"]] = r
    print("| scene, size | " + " | ".join(COLUMNS) + " |")
    print("|---" * (len(COLUMNS) + 1) + "|")
    for key in order:
        row = results[key]
        cells = []
        for m in COLUMNS:
            r = row.get(m)
            if not r:
                cells.append("")
            elif m in ("classic", "full"):  # no medium / with ISS: the no-ISS reference says nothing
                cells.append("%.1f" % r["frame_ms_median"])
            else:
                cells.append("%.1f (%.2g)" % (r["frame_ms_median"], r["rel_l1"]))
        print("| %s, %dx%d | %s |" % (key[0], key[1], key[2], " | ".join(cells)))
    print()
    print("| scene, size | ours | vs froxel-engine: faster, more exact | vs raymarch-half: faster, more exact "
          "| full-no-iss / classic | ours / classic | full / classic |")
    print("|---|---|---|---|---|---|---|")
    for key in order:
        row = results[key]
        ok = [row[m] for m in OURS if m in row and row[m]["rel_l1"] <= 1e-3 and row[m]["frac_over_5pct"] <= 0.005]
        ours = min(ok, key=lambda r: r["frame_ms_median"]) if ok else None
        cells = [ours["method"] if ours else "none within the bar"]
        for p in PEERS:
            r = row.get(p)
            if ours and r:
                cells.append("%.2fx, %.0fx" % (r["frame_ms_median"] / ours["frame_ms_median"],
                                               r["rel_l1"] / max(ours["rel_l1"], 1e-12)))
            else:
                cells.append("")
        c = row.get("classic")
        for r in (row.get("full-no-iss"), ours, row.get("full")):
            cells.append("%.2f" % (r["frame_ms_median"] / c["frame_ms_median"]) if c and r else "")
        print("| %s, %dx%d | %s |" % (key[0], key[1], key[2], " | ".join(cells)))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
