"""`python -m services.gripper`: the gripper service process."""
from __future__ import annotations

import argparse

from rosco.process import ProcessContext
from services.gripper.detect import DEFAULT_BUMP_MPS2, DEFAULT_CONTACT_N, DEFAULT_SLIP, Thresholds
from services.gripper.service import GripperService


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m services.gripper", description=__doc__)
    parser.add_argument("--contact-threshold", type=float, default=DEFAULT_CONTACT_N, metavar="N",
                        help=f"fingertip force above baseline that is a contact (default {DEFAULT_CONTACT_N:g} N)")
    parser.add_argument("--bump-threshold", type=float, default=DEFAULT_BUMP_MPS2, metavar="M_S2",
                        help=f"high-passed acceleration that is a bump (default {DEFAULT_BUMP_MPS2:g} m/s^2)")
    parser.add_argument("--slip-threshold", type=float, default=DEFAULT_SLIP, metavar="FRACTION",
                        help=f"share of the grip force lost within 0.2 s while holding that is a slip "
                             f"(default {DEFAULT_SLIP:g})")
    args = parser.parse_args(argv)
    for name in ("contact_threshold", "bump_threshold", "slip_threshold"):
        if not getattr(args, name) > 0:
            parser.error(f"--{name.replace('_', '-')} must be > 0")
    ctx = ProcessContext("gripper")
    service = GripperService(ctx, Thresholds(args.contact_threshold, args.bump_threshold, args.slip_threshold))
    service.start()
    ctx.log.info("serving the grippers on %s (contact %g N, bump %g m/s^2, slip %g)", ctx.bus.url,
                 args.contact_threshold, args.bump_threshold, args.slip_threshold)
    ctx.spin()
    service.close()
    ctx.close()


if __name__ == "__main__":
    main()
