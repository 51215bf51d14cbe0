"""tde-bag-repair BAG: rebuild the metadata.yaml and the MCAP index/summary of a bag whose recorder
was killed, so that rosbags, mcap and other rosbag2 tools open it.

The cut-short file is read front to back up to its last complete chunk; the messages are written,
bytes untouched, into a new bag at BAG; the original folder is kept beside it as BAG.cut (nothing is
deleted). What can be lost when a recorder is killed: the chunk being filled (rosbags closes a chunk
at 1 MiB of messages, about one second of this graph at 1 kHz) plus what the OS had not been handed.
"""
from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from .bag import _source, open_bag, write_bag


def repair(path) -> dict:
    path = Path(path).absolute()
    src = _source(path)   # ValueError if it is no bag
    contents = open_bag(path, raw=True)
    if not contents.partial:
        return {"bag": str(path), "repaired": False, "reason": "the bag is complete; nothing to repair",
                "counts": {t: len(v) for t, v in contents.raw.items()}}
    folder = path if path.is_dir() else src.parent
    keep = folder.with_name(folder.name + ".cut")
    if keep.exists():
        raise ValueError(f"{keep} exists already; move it away first")
    records = sorted(((t, contents.types[topic], topic, data) for topic, entries in contents.raw.items()
                      for t, data in entries), key=lambda r: r[0])
    shutil.move(str(folder), str(keep))
    write_bag(folder, ((topic, msgtype, t, data) for t, msgtype, topic, data in records))
    return {"bag": str(folder), "repaired": True, "original": str(keep), "reason": contents.reason,
            "counts": {t: len(v) for t, v in contents.raw.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-bag-repair", description=__doc__.split("\n\n")[0])
    ap.add_argument("bag")
    args = ap.parse_args(argv)
    try:
        res = repair(args.bag)
    except ValueError as exc:
        print(f"tde-bag-repair: {exc}", file=sys.stderr)
        return 2
    if not res["repaired"]:
        print(f"{res['bag']}: {res['reason']}")
        return 0
    total = sum(res["counts"].values())
    print(f"repaired {res['bag']}: {total} messages recovered "
          f"({', '.join(f'{t}={n}' for t, n in res['counts'].items())}); original kept as {res['original']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
