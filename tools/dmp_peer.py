"""The DMP peer: PyPI movement_primitives learns and reproduces a demonstration.

usage: dmp_peer.py DEMO.csv OUT.csv --basis N --formulation 2002|2013 [--goal GOAL.csv]
                   [--dt S] [--int-dt S] [--repeat K] [--step euler|euler-cython]

DEMO.csv: a header, then `time` and one column per channel. GOAL.csv: one line of goal values,
one per channel. OUT.csv: `time` and the channels of the reproduction (movement_primitives'
`dmp_open_loop` with Euler integration at --int-dt, samples every --dt, starting with the
demonstration's first finite difference as velocity, as ours does). The 2013 formulation is
`smooth_scaling=True`; the 2002 one is `smooth_scaling=False`, whose forcing term lacks the
(g - x0) factor, the same trajectory as ours for the demonstration's own start and goal.
--repeat K learns and reproduces K times and prints the mean seconds of one (the benchmark).
--step euler-cython: the same Euler scheme, compiled (movement_primitives' dmp_fast).
"""
import argparse
import time

import numpy as np
from movement_primitives.dmp import DMP
from movement_primitives.dmp._dmp import DMP_STEP_FUNCTIONS, dmp_open_loop


def run(T, Y, args, goal):
    dmp = DMP(
        n_dims=Y.shape[1],
        execution_time=T[-1] - T[0],
        dt=args.dt,
        n_weights_per_dim=args.basis,
        int_dt=args.int_dt,
        smooth_scaling=args.formulation == "2013",
    )
    dmp.imitate(T - T[0], Y)
    if goal is not None:
        dmp.configure(goal_y=goal)
    # DMP.open_loop starts at rest; ours starts with the demonstration's first finite
    # difference, which dmp_open_loop takes as start_yd.
    start_yd = (Y[1] - Y[0]) / (T[1] - T[0])
    return dmp_open_loop(
        dmp.execution_time_, 0.0, dmp.dt_, dmp.start_y, dmp.goal_y,
        dmp.alpha_y, dmp.beta_y, dmp.forcing_term, int_dt=dmp.int_dt,
        step_function=DMP_STEP_FUNCTIONS[args.step], smooth_scaling=dmp.smooth_scaling,
        start_yd=start_yd)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("demo")
    parser.add_argument("out")
    parser.add_argument("--basis", type=int, required=True)
    parser.add_argument("--formulation", choices=["2002", "2013"], required=True)
    parser.add_argument("--goal")
    parser.add_argument("--dt", type=float, default=0.01)
    parser.add_argument("--int-dt", type=float, default=0.001)
    parser.add_argument("--repeat", type=int, default=0)
    parser.add_argument("--step", choices=["euler", "euler-cython"], default="euler")
    args = parser.parse_args()
    demo = np.loadtxt(args.demo, delimiter=",", skiprows=1, ndmin=2)
    T, Y = demo[:, 0], demo[:, 1:]
    goal = None
    if args.goal:
        goal = np.loadtxt(args.goal, delimiter=",", ndmin=1)
    if args.repeat > 0:
        start = time.perf_counter()
        for _ in range(args.repeat):
            run(T, Y, args, goal)
        print((time.perf_counter() - start) / args.repeat)
        return
    T_out, Y_out = run(T, Y, args, goal)
    np.savetxt(args.out, np.column_stack([T_out, Y_out]), delimiter=",", fmt="%.17g")


if __name__ == "__main__":
    main()
