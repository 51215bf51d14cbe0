"""tde-graph: start recorder, controller and simulator as three processes
(the stand-in for `ros2 launch tde_bringup tde_graph.launch.py`, which
this machine lacks), wait for the run to end, shut all down cleanly and print
the bag path. `--no-markers`: the recorder draws no markers of the arm; `--live`
adds tde_viz's tde-live (Foxglove on ws://127.0.0.1:8765). `--composed`: the
simulator and the controller in one process (tde_bringup's `container`), the
recorder in its own. `--params-file FILE`: a
ROS 2 parameters file for every process (a section per node: controller, simulator,
recorder; `/**` for all), which replaces tde-graph's own settings (`--param` and
`--sim-param` win over it); whatever follows `--ros-args` goes to every process
(`--ros-args --log-level warn`).

Each child runs the installed executable `<prefix>/lib/<pkg>/<exe>` exactly
as `ros2 run` would, with localhost-only discovery and one ROS_DOMAIN_ID.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from tde_analysis.progress import ProgressLine
from tde_msgs_bridge.cpu_latency import latency_setting
from tde_msgs_bridge.log_space import LogSpaceWatch, log_space_problem, ros_log_dir
from tde_msgs_bridge.node_runner import BACKSTOP_S, TEARDOWN_LIMIT_S
from tde_msgs_bridge.ros_env import apply_ros_defaults, domain_id_problem

from .wiring import ARGUMENTS, default_bag_dir, graph_nodes, namespace_of

PACKAGES = ("tde_core", "tde_msgs_bridge", "tde_sim_node", "tde_controller_node", "tde_analysis", "tde_bringup")
REPO_ROOT = Path(__file__).resolve().parents[2]


def workspace_env(environ=None) -> dict:
    """The environment for the installed executables: project ROS defaults and
    this repo's ros2_ws/install prefixes on AMENT_PREFIX_PATH."""
    env = dict(os.environ if environ is None else environ)
    install = REPO_ROOT / "ros2_ws" / "install"
    prefixes = [str(install / p) for p in PACKAGES if (install / p).is_dir()]
    current = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(dict.fromkeys(prefixes + current))
    return apply_ros_defaults(env)


def executable(pkg: str, exe: str, env: dict) -> str:
    """<prefix>/lib/<pkg>/<exe>, found through the ament index like `ros2 run`."""
    for prefix in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        path = Path(prefix) / "lib" / pkg / exe
        if prefix and path.is_file() and os.access(path, os.X_OK):
            return str(path)
    raise FileNotFoundError(
        f"no executable {exe} of package {pkg} on AMENT_PREFIX_PATH; run `make setup` (colcon build in ros2_ws) first"
    )


def _ros_args(params: dict) -> list:
    out = ["--ros-args"]
    for name, value in params.items():
        out += ["-p", f"{name}:={_yaml_value(value)}"]
    return out


def _yaml_value(value) -> str:
    """A parameter value as YAML, for `-p name:=` and for a params file alike: text as given (it
    is YAML already), Python values in YAML's flow form."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    return json.dumps(list(value) if isinstance(value, tuple) else value)


def write_params_file(path: Path, sections: dict) -> Path:
    """A ROS 2 params file with one section per node name: {node: {name: value}}."""
    lines = []
    for node, params in sections.items():
        lines += [f"{node}:", "  ros__parameters:"] + [f"    {k}: {_yaml_value(v)}" for k, v in params.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def params_file_sections(path) -> dict:
    """{node name: {parameter: value}} of a ROS 2 parameters file (sections `node:` or `/node:`
    with `ros__parameters`; `/**` applies to every node). ValueError naming what is wrong."""
    import yaml

    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read the parameters file {path}: {exc}") from None
    if not isinstance(doc, dict):
        raise ValueError(
            f"parameters file {path}: expected sections `<node>: {{ros__parameters: ...}}`, got {type(doc).__name__}"
        )
    out = {}
    for node, section in doc.items():
        params = section.get("ros__parameters") if isinstance(section, dict) else None
        if not isinstance(params, dict):
            raise ValueError(f"parameters file {path}: section {node!r} has no `ros__parameters` mapping")
        out[str(node).lstrip("/") or "/"] = params
    return out


def _without(defaults: dict, sections: dict, node: str) -> dict:
    """tde-graph's settings for `node` but those the parameters file sets (for it, or for `**`)."""
    given = set(sections.get(node, {})) | set(sections.get("**", {}))
    return {k: v for k, v in defaults.items() if k not in given}


def namespace_args(namespace) -> list:
    """The --ros-args that put a process's nodes in `namespace` (None or "": the root): the
    namespace itself and its own /clock."""
    ns = namespace_of(namespace)
    return ["-r", f"__ns:={ns}", "-r", f"/clock:={ns}/clock"] if ns else []


def _parse_params(items) -> dict:
    out = {}
    for item in items or []:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise argparse.ArgumentTypeError(f"--param takes name:=value, got {item!r}")
        out[name] = value
    return out


class Graph:
    """The three processes of one run."""

    def __init__(self, env: dict, quiet: bool = True):
        self.env = env
        self.procs: dict = {}
        self.quiet = quiet
        self.logs: dict = {}
        self.interrupted: set = set()  # the processes sent SIGINT by `interrupt`

    def start(self, name, pkg, exe, params, log_dir: Path, args=(), params_file=None, ros_args=()):
        """`params` as -p (they win over the file), `params_file` as --params-file, `ros_args`
        (what follows --ros-args on tde-graph's command line) after them."""
        log_dir.mkdir(parents=True, exist_ok=True)
        log = open(log_dir / f"{name}.log", "w")
        self.logs[name] = log
        cmd = [executable(pkg, exe, self.env), *args, "--ros-args"]
        if params_file is not None:  # first: of a parameter given twice, rcl takes the last
            cmd += ["--params-file", str(params_file)]
        cmd += _ros_args(params)[1:]
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        # Own session: a terminal Ctrl-C reaches only tde-graph, which forwards it in order.
        self.procs[name] = subprocess.Popen(
            cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )

    def wait(self, name, timeout):
        try:
            return self.procs[name].wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def interrupt(self, name):
        """SIGINT to `name` if it runs, without waiting for it (stop() waits)."""
        p = self.procs.get(name)
        if p is not None and p.poll() is None:
            try:
                p.send_signal(signal.SIGINT)
                self.interrupted.add(name)
            except ProcessLookupError:
                pass

    def stop(self, name, timeout=TEARDOWN_LIMIT_S + BACKSTOP_S + 2.0):
        """SIGINT (unless `interrupt` sent it), then SIGTERM, then SIGKILL: no orphans. The first
        wait outlasts a node's own bounds on its teardown (node_runner.TEARDOWN_LIMIT_S, and
        BACKSTOP_S after it), so a process whose DDS teardown hangs ends by itself, and says so in
        its log with where it hung, before it is killed."""
        p = self.procs.get(name)
        if p is None or p.poll() is not None:
            return None if p is None else p.returncode
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if not (sig == signal.SIGINT and name in self.interrupted):  # once is enough: it is stopping
                try:
                    p.send_signal(sig)
                except ProcessLookupError:
                    break
            try:
                return p.wait(timeout)
            except subprocess.TimeoutExpired:
                continue
        return p.wait()

    def stop_all(self):
        for name in ("container", "simulator", "controller", "recorder", "live"):
            self.stop(name)
        for log in self.logs.values():
            log.close()


def hung_teardowns(log_dir: Path, names) -> list:
    """The processes whose teardown, after their run, outlasted node_runner.TEARDOWN_LIMIT_S and
    was ended by its guard (which says so in the log) or, the GIL held, by the native backstop
    (after faulthandler's "Timeout (...)!" and the stacks)."""
    hung = []
    for name in names:
        try:
            text = (log_dir / f"{name}.log").read_text(errors="replace")
        except OSError:
            continue
        if "teardown still running after" in text or re.search(r"^Timeout \([0-9:.]+\)!$", text, re.M):
            hung.append(name)
    return hung


def hung_teardown_notes(res: dict) -> list:
    """What to say of each process of a run_graph result whose teardown hung: ended by its guard
    (its exit code), or, when the guard did not end it, by the signal that did."""
    notes = []
    for name in res["hung_teardowns"]:
        code = res["returncodes"].get(name)
        if isinstance(code, int) and code < 0:
            try:
                by = signal.Signals(-code).name
            except ValueError:
                by = f"signal {-code}"
            how = f"its guard did not end it, {by} did"
        else:
            how = f"its guard ended it, exit code {code}"
        notes.append(
            f"the {name}'s teardown hung after its run (in DDS); {how}; "
            f"where it hung: {Path(res['logs']) / f'{name}.log'}"
        )
    return notes


def sim_progress(log_path: Path) -> float:
    """Fraction of the run done, from the simulator's "progress k/n steps" log lines."""
    try:
        text = log_path.read_text()
    except OSError:
        return 0.0
    i = text.rfind("progress ")
    if i < 0:
        return 0.0
    try:
        k, n = text[i + 9 :].split(" ", 1)[0].split("/")
        return min(1.0, int(k) / max(int(n), 1))
    except ValueError:
        return 0.0


def _children_cpu() -> float:
    """User + system CPU seconds of all reaped child processes so far."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_graph(
    variant,
    case,
    duration,
    out: Path,
    reading="plant",
    seed=0,
    realtime=False,
    cumulative=False,
    controller_params=None,
    sim_params=None,
    env=None,
    timeout=None,
    log_dir=None,
    progress=None,
    monitor=None,
    cpu_latency_us: int = 0,
    composed: bool = False,
    params_file=None,
    ros_args=(),
    namespace=None,
    robot="planar2",
    engine="auto",
    markers=True,
    live=False,
) -> dict:
    """Run one experiment over ROS; returns {"bag": path, "returncodes": {...}}.
    `progress(fraction)` and `monitor({name: Popen})` are called while it runs. The simulator holds
    the CPUs' wake-up latency at `cpu_latency_us` while it runs (-1: leaves the system's idle states
    alone; see tde_msgs_bridge.cpu_latency). `composed`: the simulator and the controller run in one
    process, "container" (with a params file of a section per node), the recorder in its own.
    `params_file`: a ROS 2 parameters file given to every process (a section per node name:
    controller, simulator, recorder; `/**` for all); what it sets replaces run_graph's own
    settings, and `controller_params`/`sim_params` win over it. `ros_args`: appended to every
    process's command line after --ros-args (e.g. --log-level warn, a remap). Each process's console
    goes to `log_dir`/<name>.log (default: .<bag name>.logs beside the bag): a ValueError when its
    disk is full already; a warning on stderr, and in "log_warnings", when it or the ROS log
    directory runs short of room during the run (log_space). `namespace` (e.g. /arm1): every node
    in it, its topics under it, and /clock remapped to <namespace>/clock, so two graphs run side by
    side on one domain without hearing each other. `robot` (tde_description) and `engine` (native,
    mujoco, auto) pick the arm and its physics. `markers`: the recorder draws the arm into the bag
    and onto /tde/markers. `live`: tde_viz's tde-live too, serving the graph to Foxglove on
    ws://127.0.0.1:8765."""
    env = workspace_env(env)
    ns = namespace_of(namespace)
    ros_args = namespace_args(ns) + list(ros_args)
    problem = domain_id_problem(env)
    if problem:
        raise ValueError(problem)
    sections = params_file_sections(params_file) if params_file else {}
    if ns:  # a section for a node in the namespace, "/arm1/controller:", is that node's
        inside = ns.strip("/") + "/"
        sections = {k[len(inside) :] if k.startswith(inside) else k: v for k, v in sections.items()}
    if params_file and composed:
        raise ValueError(
            "params_file with composed: give the container's nodes their settings through "
            "controller_params and sim_params"
        )
    out = Path(out).absolute()
    log_dir = Path(log_dir) if log_dir else out.parent / f".{out.name}.logs"
    problem = log_space_problem(log_dir)
    if problem:  # the processes' consoles would be lost from the first line
        raise ValueError(problem)
    log_warnings = []
    log_watch = LogSpaceWatch(
        [log_dir, ros_log_dir(env)],
        say=lambda text: (log_warnings.append(text), print(f"tde-graph: {text}", file=sys.stderr, flush=True)),
    )
    log_watch.check()
    next_log_check = time.monotonic() + 1.0
    g = Graph(env)
    interrupted = []
    previous = signal.signal(signal.SIGINT, lambda *_: interrupted.append("SIGINT"))
    previous_term = signal.signal(signal.SIGTERM, lambda *_: interrupted.append("SIGTERM"))
    t_start, cpu_start = time.monotonic(), _children_cpu()
    try:
        files = {"params_file": Path(params_file).absolute() if params_file else None, "ros_args": tuple(ros_args)}
        nodes = {
            n.name: n
            for n in graph_nodes(
                {
                    "variant": variant,
                    "robot": robot,
                    "engine": engine,
                    "markers": bool(markers),
                    "live": bool(live),
                    "case": str(case),
                    "reading": reading,
                    "cumulative": bool(cumulative),
                    "seed": int(seed),
                    "duration_s": float(duration),
                    "lockstep": not realtime,
                    "cpu_latency_us": int(cpu_latency_us),
                },
                str(out),
            )
        }
        extra = {"controller": controller_params or {}, "simulator": sim_params or {}}
        params = {name: {**_without(n.parameters, sections, name), **extra.get(name, {})} for name, n in nodes.items()}
        for name in ("recorder", "live"):
            if name in nodes:
                n = nodes[name]
                g.start(name, n.package, n.executable, params[name], log_dir, **files)
        if composed:
            params = write_params_file(
                # a params file names nodes fully: in a namespace, "/arm1/controller"
                log_dir / "container_params.yaml",
                {f"{ns}/{name}" if ns else name: params[name] for name in ("controller", "simulator")},
            )
            g.start(
                "container",
                "tde_bringup",
                "container",
                {},
                log_dir,
                args=("controller", "simulator"),
                params_file=params,
                ros_args=files["ros_args"],
            )
        else:
            for name in ("controller", "simulator"):
                n = nodes[name]
                g.start(name, n.package, n.executable, params[name], log_dir, **files)
        host = "container" if composed else "simulator"  # the process whose end is the run's end
        limit = time.monotonic() + (timeout if timeout else 120.0 + 20.0 * float(duration))
        while not interrupted and time.monotonic() < limit:
            if g.procs[host].poll() is not None:
                break
            if any(p.poll() is not None for name, p in g.procs.items() if name != host):
                break
            if progress:
                progress(sim_progress(log_dir / f"{host}.log"))
            if monitor:
                monitor(g.procs)
            if time.monotonic() >= next_log_check:
                log_watch.check()
                next_log_check = time.monotonic() + 1.0
            time.sleep(0.25)
        if not interrupted:
            g.wait(host, 10.0)  # the simulator sends its final status, then exits
            g.interrupt("controller")  # nothing more to answer: it stops while the recorder drains
            g.wait("recorder", 30.0)  # it drains and closes by itself after that status
    finally:
        g.stop_all()
        signal.signal(signal.SIGINT, previous)
        signal.signal(signal.SIGTERM, previous_term)
    rc = {name: p.returncode for name, p in g.procs.items()}
    return {
        "bag": str(out),
        "returncodes": rc,
        "hung_teardowns": hung_teardowns(log_dir, g.procs),
        "interrupted": interrupted[0] if interrupted else None,
        "logs": str(log_dir),
        "log_warnings": log_warnings,
        "cpu_s": _children_cpu() - cpu_start,
        "wall_s": time.monotonic() - t_start,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-graph", description=__doc__.split("\n\n")[0])
    arg = ARGUMENTS  # the defaults and meanings the launch file shares (tde_bringup.wiring)
    ap.add_argument("--variant", default=arg["variant"].default, help=arg["variant"].description)
    ap.add_argument("--robot", default=arg["robot"].default, help=arg["robot"].description)
    ap.add_argument("--engine", default=arg["engine"].default, help=arg["engine"].description)
    ap.add_argument("--case", default=arg["case"].default, help=arg["case"].description)
    ap.add_argument("--reading", default=arg["reading"].default, help=arg["reading"].description)
    ap.add_argument("--cumulative", action="store_true", help=arg["cumulative"].description)
    ap.add_argument("--seed", type=int, default=arg["seed"].default, help=arg["seed"].description)
    ap.add_argument("--duration", type=float, default=arg["duration_s"].default, help=arg["duration_s"].description)
    ap.add_argument("--out", help=arg["out"].description)
    ap.add_argument("--realtime", action="store_true", help="wall-clock 1 kHz instead of lock-step")
    ap.add_argument(
        "--composed",
        action="store_true",
        help="the simulator and the controller in one process (tde_bringup container), the "
        "recorder in its own; default: three processes, as the launch file starts them",
    )
    ap.add_argument("--param", action="append", metavar="NAME:=VALUE", help="controller parameter (repeatable)")
    ap.add_argument("--sim-param", action="append", metavar="NAME:=VALUE", help="simulator parameter (repeatable)")
    ap.add_argument(
        "--cpu-latency-us",
        type=int,
        default=arg["cpu_latency_us"].default,
        metavar="US",
        help=f"{arg['cpu_latency_us'].description} (/dev/cpu_dma_latency)",
    )
    ap.add_argument("--no-markers", action="store_true", help="the recorder draws no markers of the arm")
    ap.add_argument("--live", action="store_true", help=arg["live"].description)
    ap.add_argument("--namespace", metavar="NS", help=arg["namespace"].description)
    ap.add_argument(
        "--log-dir",
        metavar="DIR",
        help="folder of the processes' console logs (default: .<bag name>.logs beside the bag)",
    )
    ap.add_argument(
        "--params-file",
        metavar="FILE",
        help=f"{arg['params_file'].description}: it replaces tde-graph's own settings, --param and --sim-param win",
    )
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    ros_args = argv[cut + 1 :]  # for every process, after its own --ros-args
    args = ap.parse_args(argv[:cut])
    problem = domain_id_problem(workspace_env())
    if problem:
        ap.error(problem)
    try:
        latency_setting(args.cpu_latency_us, "--cpu-latency-us")
    except ValueError as exc:
        ap.error(str(exc))
    try:
        cparams, sparams = _parse_params(args.param), _parse_params(args.sim_param)
    except argparse.ArgumentTypeError as exc:
        ap.error(str(exc))
    for flag, given in (("--param", cparams), ("--sim-param", sparams)):
        if given.get("robot", args.robot).strip() != args.robot:  # one arm for both nodes
            ap.error(f"{flag} robot:={given['robot']} differs from --robot {args.robot}: give the arm with --robot")
    out = Path(args.out or default_bag_dir(REPO_ROOT / "bags", args.variant, args.case, args.robot))
    if out.exists():
        ap.error(f"--out {out} exists already; give a new directory")
    print(
        f"tde-graph: {args.robot}, {args.variant}, case {args.case}, {args.duration:g} s, "
        f"{'real-time' if args.realtime else 'lock-step'}{', composed' if args.composed else ''} ...",
        file=sys.stderr,
        flush=True,
    )
    bar = ProgressLine(" ")
    try:
        res = run_graph(
            args.variant,
            args.case,
            args.duration,
            out,
            args.reading,
            args.seed,
            args.realtime,
            args.cumulative,
            cparams,
            sparams,
            progress=bar.update,
            cpu_latency_us=args.cpu_latency_us,
            composed=args.composed,
            params_file=args.params_file,
            ros_args=ros_args,
            log_dir=args.log_dir,
            namespace=args.namespace,
            robot=args.robot,
            engine=args.engine,
            markers=not args.no_markers,
            live=args.live,
        )
        bar.close()
    except ValueError as exc:
        print(f"tde-graph: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the bag's or the logs' directory cannot be made
        where = f" {exc.filename}" if exc.filename else ""
        print(f"tde-graph: cannot create{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    bad = {n: c for n, c in res["returncodes"].items() if c not in (0, None)}
    if res["log_warnings"]:
        print(f"tde-graph: the logs may be incomplete: {'; '.join(res['log_warnings'])}", file=sys.stderr)
    for note in hung_teardown_notes(res):
        print(f"tde-graph: {note}", file=sys.stderr)
    if res["interrupted"]:
        print(f"tde-graph: interrupted ({res['interrupted']}); all processes stopped", file=sys.stderr)
    if bad and not res["interrupted"]:
        print(f"tde-graph: process(es) failed: {bad}; logs in {res['logs']}", file=sys.stderr)
        for name in bad:
            tail = (Path(res["logs"]) / f"{name}.log").read_text().strip().splitlines()[-5:]
            print(f"--- {name} ---\n" + "\n".join(tail), file=sys.stderr)
    if Path(res["bag"]).exists():
        print(res["bag"])
    return 1 if (bad or res["interrupted"]) else 0


if __name__ == "__main__":
    raise SystemExit(main())
