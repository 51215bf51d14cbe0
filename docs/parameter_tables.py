"""The parameter and argument tables of docs/nodes.md, made from the tables the nodes declare.

Each node's parameters are written once, in its spec table (`PARAMETERS` of tde_sim_node.parameters
and tde_controller_node.parameters, the law's gains of tde_core.laws.factory, `parameters()` of
recorder.py, `PARAMETERS` of tde_msgs_bridge.markers and tde_viz.live, the graph's
arguments of tde_bringup.wiring); this script writes them into docs/nodes.md between the markers
`<!-- table:NAME -->` and `<!-- /table -->`. `make docs` runs it; with `--check` it only says
whether the file is up to date (a test runs that).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

NODES_MD = Path(__file__).resolve().parent / "nodes.md"
MARKED = re.compile(r"(<!-- table:(\w+) -->\n)(.*?)(<!-- /table -->)", re.S)


def _gains_table() -> str:
    """The law's gains: one column of defaults per variant, all changeable at run time."""
    from tde_controller_node.parameters import law_parameters
    from tde_core.laws import VARIANTS
    from tde_msgs_bridge.parameters import code, markdown_cell, value_text

    specs = {v: law_parameters(v) for v in VARIANTS}
    names = list(dict.fromkeys(n for v in VARIANTS for n in specs[v]))
    rows = [
        "| gain | " + " | ".join(VARIANTS) + " | range | meaning |",
        "|---|" + "---|" * len(VARIANTS) + "---|---|",
    ]
    for name in names:
        spec = next(specs[v][name] for v in VARIANTS if name in specs[v])
        values = [code(specs[v][name].default) if name in specs[v] else "" for v in VARIANTS]
        span = "–" if spec.range is None else f"[{value_text(spec.range[0])}, {value_text(spec.range[1])}]"
        rows.append(f"| `{name}` | " + " | ".join(values) + f" | {span} | {markdown_cell(spec.description)} |")
    return "\n".join(rows) + "\n"


def _arguments_table() -> str:
    """The graph's arguments: launch argument, tde-graph option, default, meaning."""
    from tde_bringup.wiring import ARGUMENTS
    from tde_msgs_bridge.parameters import code, markdown_cell

    option = {
        "duration_s": ("--duration", ""),
        "lockstep": ("--realtime", " sets false"),
        "cumulative": ("--cumulative", " sets true"),
        "markers": ("--no-markers", " sets false"),
        "live": ("--live", " sets true"),
    }
    rows = ["| launch argument | tde-graph | default | meaning |", "|---|---|---|---|"]
    for name, arg in ARGUMENTS.items():
        flag, effect = option.get(name, ("--" + name.replace("_", "-"), ""))
        rows.append(f"| `{name}` | `{flag}`{effect} | {code(arg.default)} | {markdown_cell(arg.description)} |")
    return "\n".join(rows) + "\n"


def tables() -> dict[str, str]:
    """{marker name: the table's Markdown}."""
    from tde_controller_node.parameters import PARAMETERS as CONTROLLER
    from tde_msgs_bridge.markers import PARAMETERS as MARKERS
    from tde_msgs_bridge.node_runner import CPU_LATENCY_SPEC
    from tde_msgs_bridge.parameters import USE_SIM_TIME, markdown_table
    from tde_msgs_bridge.recorder import parameters as recorder_parameters
    from tde_sim_node.parameters import PARAMETERS as SIMULATOR
    from tde_viz.live import PARAMETERS as LIVE

    common = {"cpu_latency_us": CPU_LATENCY_SPEC, "use_sim_time": USE_SIM_TIME}
    return {
        "simulator": markdown_table({**SIMULATOR, **common}),
        "controller": markdown_table({**CONTROLLER, **common}),
        "gains": _gains_table(),
        "recorder": markdown_table({**recorder_parameters("<UTC time>"), "use_sim_time": USE_SIM_TIME}),
        "markers": markdown_table({**MARKERS, "use_sim_time": USE_SIM_TIME}),
        "live": markdown_table({**LIVE, "use_sim_time": USE_SIM_TIME}),
        "graph": _arguments_table(),
    }


def render(text: str, made: dict[str, str]) -> str:
    """`text` with every marked table replaced by the one made; ValueError for an unknown marker."""
    unknown = sorted({m.group(2) for m in MARKED.finditer(text)} - set(made))
    if unknown:
        raise ValueError(f"unknown table marker(s) {unknown}; known: {', '.join(made)}")
    return MARKED.sub(lambda m: m.group(1) + made[m.group(2)] + m.group(4), text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only say whether docs/nodes.md is up to date")
    args = ap.parse_args(argv)
    text = NODES_MD.read_text()
    new = render(text, tables())
    if args.check:
        if new != text:
            print(f"{NODES_MD} is out of date: run `make docs`", file=sys.stderr)
            return 1
        return 0
    if new != text:
        NODES_MD.write_text(new)
        print(f"wrote {NODES_MD}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
