"""tde-bag-repair BAG: rebuild the metadata.yaml and the MCAP index/summary of a bag whose recorder
was killed, so that rosbags, mcap and other rosbag2 tools open it.

The cut-short file is read front to back up to its last complete chunk; the messages are written,
bytes untouched, into a new bag. BAG is a bag folder (holding nothing but .mcap files and a
metadata.yaml, as a recorder makes it) or its .mcap: the repaired bag takes the folder's name and the
original folder is kept beside it as BAG.cut. A lone .mcap among other files (a download) is only
read: the repaired bag is a new folder beside it, named after the file. The new bag is written
under a temporary name first and renamed into place, so a full disk or any write error leaves the
original as it was. A cut with no recoverable message is an error that changes nothing. What can be
lost when a recorder is killed: the chunk being filled (rosbags closes a chunk at 1 MiB of messages,
about one second of this graph at 1 kHz) plus what the OS had not been handed.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from .bag import _source, open_bag, write_bag


class RepairError(Exception):
    """The repair could not be written; nothing was changed."""


def _is_bag_folder(folder: Path) -> bool:
    """Whether `folder` holds only what a rosbag2 folder of MCAP storage does."""
    return all(p.is_file() and (p.suffix == ".mcap" or p.name == "metadata.yaml") for p in folder.iterdir())


def repair(path) -> dict:
    """Repair the bag at `path` (see the module); ValueError when it is no bag, cannot be repaired,
    or the output's name is taken; RepairError when writing fails (the original untouched)."""
    path = Path(path).absolute()
    src = _source(path)  # ValueError if it is no bag
    contents = open_bag(path, raw=True)
    counts = {t: len(v) for t, v in contents.raw.items()}
    if not contents.partial:
        return {
            "bag": str(path),
            "repaired": False,
            "reason": "the bag is complete; nothing to repair",
            "counts": counts,
        }
    if not any(counts.values()):
        raise ValueError(f"{src}: no message is recoverable ({contents.reason}); nothing was changed")
    folder = path if path.is_dir() else src.parent
    in_place = _is_bag_folder(folder)
    target = folder if in_place else src.with_suffix("")
    keep = folder.with_name(folder.name + ".cut") if in_place else None
    for taken in (keep, None if in_place else target):
        if taken is not None and taken.exists():
            raise ValueError(f"{taken} exists already; move it away first (nothing was changed)")
    records = sorted(
        ((t, contents.types[topic], topic, data) for topic, entries in contents.raw.items() for t, data in entries),
        key=lambda r: r[0],
    )
    tmp = target.with_name(f".{target.name}.repairing")
    shutil.rmtree(tmp, ignore_errors=True)  # a repair that was itself killed
    try:
        write_bag(tmp, ((topic, msgtype, t, data) for t, msgtype, topic, data in records))
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise RepairError(
            f"cannot write the repaired bag beside {src} ({exc.strerror or exc}); nothing was changed"
        ) from None
    if in_place:
        folder.rename(keep)
    tmp.rename(target)
    return {
        "bag": str(target),
        "repaired": True,
        "original": str(keep if in_place else src),
        "reason": contents.reason,
        "counts": counts,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-bag-repair", description=__doc__.split("\n\n")[0])
    ap.add_argument("bag")
    args = ap.parse_args(argv)
    try:
        res = repair(args.bag)
    except ValueError as exc:
        print(f"tde-bag-repair: {exc}", file=sys.stderr)
        return 2
    except RepairError as exc:
        print(f"tde-bag-repair: {exc}", file=sys.stderr)
        return 1
    if not res["repaired"]:
        print(f"{res['bag']}: {res['reason']}")
        return 0
    total = sum(res["counts"].values())
    kept = "kept as" if res["original"].endswith(".cut") else "left as it was:"
    print(
        f"repaired {res['bag']}: {total} messages recovered "
        f"({', '.join(f'{t}={n}' for t, n in res['counts'].items())}); original {kept} {res['original']}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
