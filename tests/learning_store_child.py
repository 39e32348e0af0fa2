"""The learner's side of tests/test_learning_store.py's crash test: adds labels until killed.

`labels HOME ROOT UNTIL`: opens the store, reads how many labels are committed, prints
`ready N`, then goes on from label N + 1 to UNTIL, one transaction each, with a scan (its
candidates and a self-checking image file) every PER_SCAN labels and a history entry every 25.
Everything a label holds follows from its number, so the test can tell a complete row.

`atomic PATH`: rewrites PATH with write_file_atomically, alternating two large contents, forever.
"""
from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

from learning.store import LearnerStore
from rosco.files import write_file_atomically

ACTION = "light_on"
PER_SCAN = 50
FEATURE_DIM = 64
PRACTICE_POSES = 4
IMAGE_BYTES = 1 << 20
MAGIC = b"SCANIMG1"


def scan_arrays(s: int) -> tuple[np.ndarray, np.ndarray]:
    """Scan s's candidates (0-based scan index): positions (PER_SCAN, 3), features (PER_SCAN, FEATURE_DIM)."""
    rng = np.random.default_rng(s)
    return (rng.normal(size=(PER_SCAN, 3)).astype(np.float32),
            rng.normal(size=(PER_SCAN, FEATURE_DIM)).astype(np.float32))


def image(s: int) -> bytes:
    """A file that shows whether it is whole: magic, scan index, payload, the payload's SHA-256."""
    payload = np.random.default_rng(10_000 + s).integers(0, 256, IMAGE_BYTES, dtype=np.uint8).tobytes()
    return MAGIC + s.to_bytes(8, "little") + payload + hashlib.sha256(payload).digest()


def image_is_whole(data: bytes) -> bool:
    body, digest = data[len(MAGIC) + 8:-32], data[-32:]
    return data.startswith(MAGIC) and len(body) == IMAGE_BYTES and hashlib.sha256(body).digest() == digest


def label_of(n: int) -> dict:
    """What label n (1-based) is: its scan index, candidate, sign, source and reading."""
    return {"scan": (n - 1) // PER_SCAN, "candidate": (n - 1) % PER_SCAN, "label": 1 if n % 3 else -1,
            "source": "practice", "reading": {"n": n, "intensity_change": n / 1000.0}, "stamp": float(n)}


def add_labels(home: str, root: Path, until: int) -> None:
    store = LearnerStore(home, root=root)
    if ACTION not in {a.name for a in store.actions()}:
        store.create_action(ACTION, deployment="living_light", behavior="behaviors/light_switch.yaml",
                            verification="light_changed", seed=(0.0, 0.0, 0.0), complement="light_off")
    while len(store.practice_poses(ACTION)) < PRACTICE_POSES:
        store.add_practice_pose(ACTION, (1.0, float(len(store.practice_poses(ACTION))), 0.0))
    committed = store.label_count(ACTION)
    print(f"ready {committed}", flush=True)
    scans = [scan.id for scan in store.scans(ACTION)]
    for n in range(committed + 1, until + 1):
        want = label_of(n)
        while len(scans) <= want["scan"]:
            s = len(scans)
            positions, features = scan_arrays(s)
            scans.append(store.add_scan(ACTION, positions, features, images={"rgb.jpg": image(s)}, stamp=float(s),
                                        practice_pose=s % PRACTICE_POSES + 1).id)
        store.add_label(ACTION, scans[want["scan"]], want["candidate"], want["label"], want["source"],
                        reading=want["reading"], stamp=want["stamp"])
        if n % 25 == 0:
            store.record_history(ACTION, margin=n % 7, detail={"n": n})
    store.close()
    print(f"done {until}", flush=True)


def rewrite_forever(path: Path) -> None:
    contents = [bytes([i]) * (8 << 20) for i in (1, 2)]
    write_file_atomically(path, contents[0])
    print("ready", flush=True)
    i = 0
    while True:
        i += 1
        write_file_atomically(path, contents[i % 2])


if __name__ == "__main__":
    if sys.argv[1] == "labels":
        add_labels(sys.argv[2], Path(sys.argv[3]), int(sys.argv[4]))
    else:
        rewrite_forever(Path(sys.argv[2]))
