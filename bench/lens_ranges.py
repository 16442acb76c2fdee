"""Ground-plane ranges on the simulator rendered through a fisheye lens: the camera model with the
lens's camera_info against the pinhole of the same K.

Run: `.venv/bin/python -m bench.lens_ranges` (about 15 s). The lens is equidistant with
D = -0.02 0.01 0 0 on the simulator's camera (f = 320 px, 640x480, 0.80 m, pitched 40 degrees);
the ball (hue 20) is detected by the ODM and its centre ranged on the plane z = ball radius.
The issue's target: within 5 % at 1-6 m.
"""

from __future__ import annotations

import math

from tracklens.drivers.sim.camera import DEFAULT_CAMERA as SIM
from tracklens.drivers.sim.lens import DistortedRenderer, Lens
from tracklens.drivers.sim.simulator import BALL_RADIUS_M
from tracklens.drivers.sim.still import still_scene
from tracklens.pipelines.ball.acd import HueInterval
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import OdmConfig, detect_ball

LENS = Lens("equidistant", (-0.02, 0.01, 0.0, 0.0))
HUE = 20


def main() -> None:
    renderer = DistortedRenderer(SIM, BALL_RADIUS_M, LENS)
    base = (SIM.width, SIM.height, SIM.fx, SIM.fy, SIM.cx, SIM.cy, SIM.mount_height_m)
    fisheye = PinholeCamera(*base, SIM.pitch_deg, "equidistant", LENS.d)
    pinhole = PinholeCamera(*base, SIM.pitch_deg)
    print("distance m  bearing deg  lens model m (err %)  pinhole m (err %)")
    worst = {"lens": 0.0, "pinhole": 0.0}
    for distance in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0):
        for bearing in (0.0, 15.0, 30.0):
            image, _ = renderer.render(still_scene(distance, bearing, ball_hue=HUE, clutter=False))
            det = detect_ball(image, HueInterval(HUE - 9, HUE + 9), OdmConfig()).detection
            if det is None:
                print(f"{distance:10.1f}  {bearing:11.0f}  no detection")
                continue
            row = [f"{distance:10.1f}  {bearing:11.0f}"]
            for name, camera in (("lens", fisheye), ("pinhole", pinhole)):
                ground = camera.pixel_to_ground(det.u, det.v, BALL_RADIUS_M)
                r = math.hypot(*ground) if ground is not None else math.inf
                err = 100.0 * (r - distance) / distance
                worst[name] = max(worst[name], abs(err))
                row.append(f"{r:8.3f} ({err:+6.1f})")
            print("  ".join(row))
    print(f"worst: lens model {worst['lens']:.1f} %, pinhole {worst['pinhole']:.1f} %")


if __name__ == "__main__":
    main()
