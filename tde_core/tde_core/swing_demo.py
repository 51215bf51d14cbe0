"""`tde-demo-swing`: the arm swinging freely under gravity and friction (no controller)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from .integrator import ArmState, rk4_step
from .kinematics import forward_kinematics
from .model import ArmModel, kinetic_energy, potential_energy


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds (default 3)")
    ap.add_argument("--theta", type=float, nargs=2, default=[0.0, 0.5], metavar=("TH1", "TH2"))
    args = ap.parse_args(argv)
    model = ArmModel()
    state = ArmState(0.0, np.array(args.theta), np.zeros(2))
    dt = 1e-3
    print(f"{'t [s]':>6} {'theta1':>9} {'theta2':>9} {'dtheta1':>9} {'dtheta2':>9} {'x':>8} {'y':>8} {'E [J]':>9}")
    steps = int(round(args.duration / dt))
    for k in range(steps + 1):
        if k % 250 == 0:
            x = forward_kinematics(model.link_lengths, state.theta)
            e = float(kinetic_energy(model, state.theta, state.dtheta) + potential_energy(model, state.theta))
            print(
                f"{state.t:6.2f} {state.theta[0]:9.4f} {state.theta[1]:9.4f} {state.dtheta[0]:9.4f} "
                f"{state.dtheta[1]:9.4f} {x[0]:8.4f} {x[1]:8.4f} {e:9.4f}"
            )
        state = rk4_step(model, state, np.zeros(2), dt)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
