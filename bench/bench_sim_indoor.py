"""Indoor simulator cost: ms per frame pair (both 320x240 pan/tilt cameras) on one core
(budget: 10 ms for both). Times are this thread's CPU time (the machine is shared; wall
time would count other processes' load).

Run: .venv/bin/python bench/bench_sim_indoor.py
Per scenario: the whole stream per frame pair (rendering both cameras, truth masks, laser,
odometry, base physics) with the robot driven by a simple pursuit so that the views change,
and the renderer alone (both cameras) on the same states; median and 95th percentile.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tracklens.drivers.messages import PanTiltCommand, PanTiltState, VelocityCommand
from tracklens.drivers.sim.indoor import FOLLOW_SCENARIOS, FollowSimulator, FollowTruth
from tracklens.drivers.sim.indoor.camera import camera_pose
from tracklens.drivers.sim.indoor.render import person_frame

SECONDS = 8.0


def bench(name: str) -> tuple[np.ndarray, np.ndarray]:
    sim = FollowSimulator(name, seed=1)
    pair, render = [], []
    t_prev = time.thread_time()
    states: dict[str, PanTiltState] = {}
    for msg in sim.stream(SECONDS):
        if isinstance(msg, PanTiltState):
            states[msg.camera_id] = msg
        if not isinstance(msg, FollowTruth):
            continue
        now = time.thread_time()
        pair.append(now - t_prev)
        # the renderer alone on this instant (both cameras)
        t = msg.stamp_ns / 1e9 - 1_700_000_000
        pf = person_frame(sim.person.parts(t), np.asarray(sim.person.position(t)), 0.32)
        r0 = time.thread_time()
        for spec in sim.cameras:
            st = states[spec.camera_id]
            cp = camera_pose(spec, sim._sim_cams[spec.camera_id], sim.base.pose, st.pan, st.tilt)
            sim.renderer().render(cp, pf, np.ones(3), None)
        render.append(time.thread_time() - r0)
        # a crude follower so that the robot and the heads move
        bearing = msg.target_bearing_rad
        v = 0.7 if msg.target_distance_m > 1.5 else 0.0
        sim.command_velocity(VelocityCommand(msg.stamp_ns, v, 0.0, 1.5 * bearing))
        for spec in sim.cameras:
            sim.command_pan_tilt(PanTiltCommand(msg.stamp_ns, spec.camera_id, bearing, 0.1))
        t_prev = time.thread_time()
    return np.array(pair[1:]) * 1e3, np.array(render[1:]) * 1e3


def main() -> None:
    cv2.setNumThreads(1)
    for name in FOLLOW_SCENARIOS:
        s, r = bench(name)
        print(
            f"{name:15s} stream {np.median(s):5.2f} ms/pair (p95 {np.percentile(s, 95):5.2f})"
            f"   render {np.median(r):5.2f} ms/pair (p95 {np.percentile(r, 95):5.2f})"
        )


if __name__ == "__main__":
    main()
