"""tde-animate: the arm, its desired path and the end effector's trail, from a bag, as a GIF.

    tde-animate BAG OUT.gif [--window T0 T1] [--fps 10] [--trail 2.0]

The arm is the URDF's forward kinematics (tde_core.robot.RobotKinematics.chain_points) of the
recorded joint positions: the bag's /robot_description, or for a bag without one the recorded
robot's description (tde_description), with the plant's link lengths of the run's scenario where
they vary (the paper's case 1 read by the plant), so that the drawn tip is the recorded x. The
trail is x, the path x_d, as tde-score reads them (tde_analysis.bag_run.load_run); a path in space
is drawn in its two widest axes, as the report's figures draw it. The window defaults to the
whole run; `tde-score --report` animates its scoring window. At most MAX_FRAMES frames, evenly
spaced.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

MAX_FRAMES = 150
FIGURE_INCHES, DPI = 4.5, 80  # 360 x 360 pixels


def arm_kinematics(path):
    """RobotKinematics of the arm that made the bag at `path` (ValueError if none can be found)."""
    import tde_description
    from tde_core.robot import RobotKinematics, tip_link
    from tde_msgs_bridge import contract as c

    from .bag import read_bag
    from .bag_run import controller_robot

    msgs = read_bag(path, [c.ROBOT_DESCRIPTION, c.CONTROLLER_CONFIG])
    described = msgs.get(c.ROBOT_DESCRIPTION)
    if described:
        urdf = described[-1][1].data
        return RobotKinematics(urdf, tip_link(urdf), (0, 1, 2))
    d = controller_robot([(t, m.data) for t, m in msgs.get(c.CONTROLLER_CONFIG, [])])
    return RobotKinematics(tde_description.urdf_text(d.name), d.ee_frame, (0, 1, 2))


def plant_length_scale(path):
    """The recorded run's plant link scale over time (tde_msgs_bridge.markers.plant_length_scale of
    the simulator's first "running" /sim/status), or None: the URDF's arm."""
    from tde_msgs_bridge import contract as c
    from tde_msgs_bridge.markers import plant_length_scale as of_scenario

    from .bag import read_bag
    from .bag_run import json_docs

    status = json_docs([(t, m.data) for t, m in read_bag(path, [c.SIM_STATUS]).get(c.SIM_STATUS, [])])
    running = next((d for d in status if d.get("state") == "running" and isinstance(d.get("scenario"), dict)), None)
    return of_scenario(running["scenario"]) if running else None


def animate(
    run,
    kin,
    out,
    window=None,
    fps: float = 10.0,
    trail_s: float = 2.0,
    title: str = "",
    length_scale=None,
    speed: float = 1.0,
) -> dict:
    """Write the GIF of `run` (a BagRun with joint positions) drawn with `kin` to `out`, over
    `window` (t0, t1) [s] of the run's time (default: all of it), `fps` frames a second, each
    second of the GIF `speed` seconds of the run; {"frames", "bytes", "window"}. `length_scale`:
    t [s of stamps] -> the arm's link scale at t (plant_length_scale), or None."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    from tde_core.figures import path_plane

    if run.theta is None or not len(run.t):
        raise ValueError(f"{run.path}: no joint states to draw the arm from")
    t0, t1 = (float(run.t[0]), float(run.t[-1])) if window is None else (float(window[0]), float(window[1]))
    if not (t1 > t0 and fps > 0 and speed > 0 and trail_s >= 0):
        raise ValueError(
            f"the window must run forward, fps and speed be > 0 and the trail >= 0; "
            f"got {t0}..{t1} s, fps {fps}, speed {speed}, trail {trail_s} s"
        )
    inside = (run.t >= t0) & (run.t <= t1)
    if not inside.any():
        raise ValueError(
            f"{run.path}: no sample in the window {t0:g}..{t1:g} s (the run spans {run.t[0]:g}..{run.t[-1]:g} s)"
        )
    frames = np.linspace(t0, t1, int(min(MAX_FRAMES, max(2, round((t1 - t0) / speed * fps)))))
    x_d, x = np.asarray(run.x_d, float), np.asarray(run.x, float)
    pad = lambda v: np.pad(v, ((0, 0), (0, 3 - v.shape[1])))  # noqa: E731  (planar: z = 0)
    x_d3, x3 = pad(x_d), pad(x)
    a, b = path_plane(x_d[inside])
    chains = []
    for f in frames:
        if length_scale is not None:
            kin.set_length_scale(length_scale(f + run.t0_ns / 1e9))
        chains.append(kin.chain_points(run.theta[min(np.searchsorted(run.t, f), len(run.t) - 1)]))
    every = np.concatenate([np.concatenate(chains), x_d3[inside], x3[inside]])
    lo, hi = every[:, [a, b]].min(axis=0), every[:, [a, b]].max(axis=0)
    margin = 0.08 * float(max(hi - lo))

    fig, ax = plt.subplots(figsize=(FIGURE_INCHES, FIGURE_INCHES), dpi=DPI, layout="constrained")
    ax.plot(x_d3[inside, a], x_d3[inside, b], "k--", lw=1, label="desired")
    (trail,) = ax.plot([], [], color="C1", lw=1.5, label="end effector")
    (arm,) = ax.plot([], [], "-o", color="C0", lw=3, ms=5, label="arm")
    (target,) = ax.plot([], [], "x", color="k", ms=8)
    ax.set_xlim(lo[0] - margin, hi[0] + margin), ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_aspect("equal"), ax.grid(True)
    ax.set_xlabel(f"{'xyz'[a]} [m]"), ax.set_ylabel(f"{'xyz'[b]} [m]")
    ax.legend(loc="lower right", fontsize=7)
    heading = ax.set_title("")

    def draw(k):
        f = frames[k]
        i = min(np.searchsorted(run.t, f), len(run.t) - 1)
        seen = (run.t >= f - trail_s) & (run.t <= f)
        arm.set_data(chains[k][:, a], chains[k][:, b])
        trail.set_data(x3[seen, a], x3[seen, b])
        target.set_data([x_d3[i, a]], [x_d3[i, b]])
        heading.set_text(f"{title}  t = {f:.2f} s".strip())
        return arm, trail, target, heading

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # One draw per frame: the layout is made once, on the first, and then kept (the frames move
    # the artists only). matplotlib's FuncAnimation with PillowWriter draws each frame three
    # times, laying it out again each time: 0.2 s a frame here against 0.07 s.
    fig.canvas.draw()
    fig.set_layout_engine("none")
    images = []
    for k in range(len(frames)):
        draw(k)
        fig.canvas.draw()
        images.append(Image.frombuffer("RGBA", fig.canvas.get_width_height(), bytes(fig.canvas.buffer_rgba())))
    images[0].save(out, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    plt.close(fig)
    return {"frames": len(frames), "bytes": out.stat().st_size, "window": [t0, t1]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tde-animate", description=__doc__.split("\n\n")[0])
    ap.add_argument("bag", metavar="BAG")
    ap.add_argument("out", metavar="OUT", help="the GIF to write")
    ap.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"), help="of the run's time [s]")
    ap.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    ap.add_argument("--trail", type=float, default=2.0, metavar="S", help="the trail's length [s] (default 2)")
    ap.add_argument("--speed", type=float, default=1.0, help="seconds of the run per second of the GIF (default 1)")
    args = ap.parse_args(argv)
    from .bag_run import load_run

    try:
        run = load_run(args.bag)
        kin, scale = arm_kinematics(args.bag), plant_length_scale(args.bag)
        done = animate(run, kin, args.out, args.window, args.fps, args.trail, Path(args.bag).name, scale, args.speed)
    except ValueError as exc:
        print(f"tde-animate: {exc}", file=sys.stderr)
        return 2
    print(f"{args.out}: {done['frames']} frames, {done['bytes'] / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
