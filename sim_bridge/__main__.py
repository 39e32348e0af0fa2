"""`python -m sim_bridge`: the simulated PR2 and home as a process of the launch set."""
from __future__ import annotations

import argparse
import os
import sys

from rosco.errors import UserError
from rosco.process import ProcessContext
from sim_bridge.bridge import SimBridge


def parse_rtf(text: str) -> float | None:
    if text == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--rtf takes a number > 0 or 'max', not {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"--rtf must be > 0 (or 'max'), got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim_bridge", description=__doc__)
    parser.add_argument("--home", default="default", help="home name (sim_bridge/worlds/NAME, site data in homes/NAME) or home.yaml path")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    parser.add_argument("--rtf", default=os.environ.get("ROSCO_RTF") or "1",
                        help="real-time factor, or 'max' as fast as it can (default: $ROSCO_RTF, else 1)")
    parser.add_argument("--gui", action="store_true", default=os.environ.get("ROSCO_GUI") == "1",
                        help="open PyBullet's window (default: on when ROSCO_GUI=1)")
    parser.add_argument("--stream-hz", type=float, default=0.0,
                        help="stream the head RGB-D camera at this sim rate (default 0: snapshots only)")
    parser.add_argument("--start-room", help="start at a random collision-free pose in this room")
    parser.add_argument("--start-pose", metavar="NAME|X,Y,YAW", default=os.environ.get("ROSCO_START_POSE") or None,
                        help="start at a pose the home names (homes/NAME/site.yaml robot_start.poses), or at x,y (m) and yaw (deg) "
                             "(default: $ROSCO_START_POSE, else the home's default)")
    parser.add_argument("--start-holding", metavar="SIDE:OBJECT", default=os.environ.get("ROSCO_START_HOLDING") or None,
                        help="start with that arm untucked and the home's graspable object closed in its gripper, "
                             "e.g. right:pill_box (default: $ROSCO_START_HOLDING, else empty-handed)")
    parser.add_argument("--lighting-variation", type=float, default=1.0,
                        help="how much this run's light differs from the nominal one, drawn from --seed "
                             "(0: none; default 1)")
    parser.add_argument("--camera-errors", type=float, default=float(os.environ.get("ROSCO_CAMERA_ERRORS") or 1.0),
                        help="how far the head camera is off its calibration (mount, intrinsics) and how noisy its "
                             "images are, drawn from --seed, as a multiple of docs/sim_bridge.md's magnitudes "
                             "(0: exact and noise-free; default 1, or $ROSCO_CAMERA_ERRORS)")
    args = parser.parse_args(argv)
    try:
        args.rtf = parse_rtf(args.rtf)
    except argparse.ArgumentTypeError as err:   # from $ROSCO_RTF too, so say where it came from
        parser.error(f"{err} (--rtf, or $ROSCO_RTF)")
    if args.gui and not os.environ.get("DISPLAY"):
        print("sim_bridge: error: --gui (or ROSCO_GUI=1) needs a display, and DISPLAY is not set: run it "
              "on a desktop session (or under xvfb-run), or leave the GUI off", file=sys.stderr)
        return 2
    ctx = ProcessContext("sim_bridge")
    try:
        bridge = SimBridge(ctx.bus, home=args.home, seed=args.seed, gui=args.gui,
                           stream_hz=args.stream_hz, start_room=args.start_room, start_pose=args.start_pose,
                           lighting_variation=args.lighting_variation, start_holding=args.start_holding,
                           camera_errors=args.camera_errors)
    except UserError as err:     # e.g. every problem of the home's files, one line each
        for line in str(err).splitlines():
            print(f"sim_bridge: error: {line}", file=sys.stderr)
        return 2
    ctx.bus.start()
    ctx.log.info("simulating home '%s' at %s x real time on %s", bridge.home.name,
                 "max" if args.rtf is None else f"{args.rtf:g}", ctx.bus.url)
    try:
        bridge.run(ctx.stop, rtf=args.rtf)
    finally:
        bridge.close()
        ctx.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
