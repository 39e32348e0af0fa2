"""The learner's store: every table round-trips (arrays bit for bit), mistakes get one-line errors
naming what to fix, a newer schema is refused, and a learner SIGKILLed at random moments restarts
from its last committed label with nothing lost and no corrupt row."""
from __future__ import annotations

import math
import threading
import os
import random
import selectors
import signal
import sqlite3
import subprocess
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest

from learning.store import DATABASE_FILE, SCHEMA_VERSION, LearnerStore, LearnerStoreError, PcaBasis
from rosco.files import is_temporary, write_file_atomically
from tests import learning_store_child as child
from tests.support import Processes, wait_for

SWITCH = dict(deployment="living_light", behavior="behaviors/light_switch.yaml", verification="light_changed")


def bits(array: np.ndarray) -> tuple[str, tuple[int, ...], bytes]:
    return array.dtype.str, array.shape, array.tobytes()


@pytest.fixture
def store() -> Iterator[LearnerStore]:
    with LearnerStore("default") as opened:
        opened.create_action("light_on", **SWITCH, seed=(0.01, -0.02, 0.03), complement="light_off",
                             verification_params={"threshold": 0.02, "frames": 7})
        yield opened


def candidates(n: int = 40, dim: int = 16, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3)).astype(np.float32), rng.normal(size=(n, dim)).astype(np.float32)


# -- round trips -----------------------------------------------------------------------------

def test_the_store_lives_under_rosco_home_in_wal_mode_with_foreign_keys_and_a_schema_version(store: LearnerStore):
    assert store.path == Path(os.environ["ROSCO_HOME"]) / "learning" / "default" / DATABASE_FILE
    assert store.images == store.path.parent / "images"
    db = store._connection()
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert db.execute("PRAGMA foreign_keys").fetchone()[0] == 1
    assert db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()[0] == str(SCHEMA_VERSION)
    # No model is ever pickled: no table but the arrays' ones has a BLOB column.
    blobs = {table for (table,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
             for column in db.execute(f"PRAGMA table_info({table})") if column["type"] == "BLOB"}
    assert blobs == {"scans", "pca_arrays"}


def test_actions_round_trip_and_change(store: LearnerStore):
    action = store.action("light_on")
    assert (action.deployment, action.behavior, action.verification, action.complement) == (
        "living_light", "behaviors/light_switch.yaml", "light_changed", "light_off")
    assert action.verification_params == {"threshold": 0.02, "frames": 7}
    assert action.seed == (0.01, -0.02, 0.03) and action.seed_frame == "task_living_light"
    store.create_action("light_off", **SWITCH, seed=(0, 0, 0), complement="light_on", seed_frame="tag_3")
    assert [a.name for a in store.actions()] == ["light_off", "light_on"]
    assert store.action("light_off").seed_frame == "tag_3"
    changed = store.update_action("light_on", complement=None, seed=(0.1, 0.2, 0.3), verification_params={})
    assert (changed.complement, changed.seed, changed.verification_params) == (None, (0.1, 0.2, 0.3), {})
    assert changed.behavior == action.behavior and changed.created == action.created
    with LearnerStore("default") as again:            # another process sees what was committed
        assert again.action("light_on") == changed


def test_unknown_or_bad_names_get_errors_that_name_them_and_suggest(store: LearnerStore):
    with pytest.raises(LearnerStoreError, match=r"no learning action named 'ligth_on' .*did you mean 'light_on'\?"):
        store.action("ligth_on")
    with pytest.raises(LearnerStoreError, match=r"'drawer_pull' .*known: light_on"):
        store.labels("drawer_pull")
    with pytest.raises(LearnerStoreError, match="'light_on' already exists"):
        store.create_action("light_on", **SWITCH, seed=(0, 0, 0))
    with pytest.raises(LearnerStoreError, match="'2nd' is not usable"):
        store.create_action("2nd", **SWITCH, seed=(0, 0, 0))
    with pytest.raises(LearnerStoreError, match="seed point .* 3 finite numbers"):
        store.create_action("other", **SWITCH, seed=(0, math.nan, 0))
    with pytest.raises(LearnerStoreError, match="plain JSON"):
        store.create_action("other", **SWITCH, seed=(0, 0, 0), verification_params={"f": object()})
    assert [a.name for a in store.actions()] == ["light_on"]      # nothing half-made
    with LearnerStore("other_home") as empty:
        with pytest.raises(LearnerStoreError, match="it has none yet"):
            empty.action("light_on")


def test_scans_keep_their_candidates_bit_exact_and_their_images_as_files(store: LearnerStore):
    store.add_practice_pose("light_on", (1.5, -0.5, math.pi / 2))
    positions, features = candidates()
    rgb, depth = os.urandom(50_000), os.urandom(20_000)
    scan = store.add_scan("light_on", positions, features, images={"rgb.jpg": rgb, "depth.png": depth}, stamp=12.5,
                          practice_pose=1, base_pose=(0.5, 0.25, 0.1))
    assert (scan.action, scan.stamp, scan.candidates, scan.feature_dim) == ("light_on", 12.5, 40, 16)
    assert (scan.practice_pose, scan.base_pose, scan.basis_version) == (1, (0.5, 0.25, 0.1), None)
    assert sorted(scan.images) == ["depth.png", "rgb.jpg"]
    assert all(not Path(f).is_absolute() and f.startswith("light_on/") for f in scan.images.values())
    assert store.read_image(scan.id, "rgb.jpg") == rgb and store.read_image(scan.id, "depth.png") == depth
    assert store.image_path(scan.id, "rgb.jpg") == store.images / scan.images["rgb.jpg"]
    got_positions, got_features = store.candidates(scan.id)
    assert bits(got_positions) == bits(positions) and bits(got_features) == bits(features)
    assert store.scans("light_on") == [scan] and store.scan(scan.id) == scan
    assert store.practice_poses("light_on")[0].visits == 1
    as_float64 = store.add_scan("light_on", positions.astype(np.float64), None)   # stored as float32
    assert bits(store.candidates(as_float64.id)[0]) == bits(positions)
    assert store.candidates(as_float64.id)[1].shape == (40, 0)
    with pytest.raises(LearnerStoreError, match="has no image 'mono.png'; it has depth.png, rgb.jpg"):
        store.image_path(scan.id, "mono.png")
    with pytest.raises(LearnerStoreError, match=r"must be \(n, 3\)"):
        store.add_scan("light_on", features, features)
    with pytest.raises(LearnerStoreError, match="40 candidate positions but 39 feature vectors"):
        store.add_scan("light_on", positions, features[:-1])
    assert store.pixels(scan.id) is None and not scan.has_pixels
    pixels = (positions[:, :2] * 100).astype(np.float32)
    with_pixels = store.add_scan("light_on", positions, features, pixels=pixels)
    assert with_pixels.has_pixels and bits(store.pixels(with_pixels.id)) == bits(pixels)
    with pytest.raises(LearnerStoreError, match=r"pixels must be \(40, 2\)"):
        store.add_scan("light_on", positions, features, pixels=pixels[:-1])


def test_a_scan_that_cannot_be_stored_leaves_no_image_file(store: LearnerStore):
    positions, features = candidates()
    for wrong, message in (({"practice_pose": 3}, "no practice pose 3: it has none yet"),
                           ({"basis_version": 2}, "no PCA basis version 2")):
        with pytest.raises(LearnerStoreError, match=message):
            store.add_scan("light_on", positions, features, images={"rgb.jpg": b"jpeg"}, **wrong)
    with pytest.raises(LearnerStoreError, match="no learning action named 'light'"):
        store.add_scan("light", positions, features, images={"rgb.jpg": b"jpeg"})
    assert store.scans("light_on") == []
    assert not [p for p in store.images.rglob("*") if p.is_file()]


def test_labels_are_numbered_in_order_and_the_dataset_loads_bit_exact(store: LearnerStore):
    store.add_practice_pose("light_on", (1.0, 0.0, 0.0))
    positions, features = candidates(seed=1)
    first = store.add_scan("light_on", positions, features, practice_pose=1)
    taken = [(first.id, 3, 1, "seed"), (first.id, 7, -1, "seed"), (first.id, 3, 1, "practice")]
    second = store.add_scan("light_on", positions[::-1], features[::-1], practice_pose=1)
    taken += [(second.id, 0, -1, "practice"), (second.id, 39, 1, "execution"), (second.id, 5, -1, "retry")]
    for i, (scan_id, candidate, label, source) in enumerate(taken):
        stored = store.add_label("light_on", scan_id, candidate, label, source, reading={"change": i / 10},
                                 stamp=100.0 + i)
        assert stored.n == i + 1
    custom = store.add_label("light_on", second.id, 1, 1, "execution", point=(0.5, 0.6, 0.7))
    assert custom.n == 7 and custom.point == (0.5, 0.6, 0.7)
    labels = store.labels("light_on")
    assert [(l.scan, l.candidate, l.label, l.source) for l in labels[:6]] == taken
    assert labels[4].reading == {"change": 0.4} and labels[4].stamp == 104.0
    assert labels[0].point == tuple(float(v) for v in positions[3])
    assert store.label_count("light_on") == 7 and [l.n for l in store.labels("light_on", since=5)] == [6, 7]
    assert store.labeled_candidates(first.id) == {3, 7}
    # Labels this view: only those on the pose's latest scan.
    assert store.practice_poses("light_on")[0].labels_this_view == 4 and store.practice_poses("light_on")[0].visits == 2

    features_of = {first.id: features, second.id: features[::-1]}
    points_of = {first.id: positions, second.id: positions[::-1]}
    data = store.dataset("light_on")
    assert data.features.dtype == np.float32 and data.features.shape == (7, 16)
    expected = np.stack([features_of[l.scan][l.candidate] for l in labels])
    assert bits(data.features) == bits(expected)
    acted_at = np.stack([points_of[l.scan][l.candidate] for l in labels[:6]]).astype(float)
    assert bits(data.positions[:6]) == bits(acted_at)
    assert data.positions[6].tolist() == [0.5, 0.6, 0.7]
    assert data.labels.tolist() == [1, -1, 1, -1, 1, -1, 1]
    features_3, _, labels_3 = store.dataset("light_on", up_to=3)
    assert bits(features_3) == bits(expected[:3]) and labels_3.tolist() == [1, -1, 1]
    assert store.dataset("light_on", sources=["seed"]).labels.tolist() == [1, -1]
    empty = store.dataset("light_on", up_to=0)
    assert empty.features.shape == (0, 0) and empty.positions.shape == (0, 3) and empty.labels.shape == (0,)

    with pytest.raises(LearnerStoreError, match=r"has 40 candidates: 40 is not one of them \(0..39\)"):
        store.add_label("light_on", first.id, 40, 1, "practice")
    with pytest.raises(LearnerStoreError, match=r"\+1 \(success\) or -1 \(failure\), not 0"):
        store.add_label("light_on", first.id, 1, 0, "practice")
    with pytest.raises(LearnerStoreError, match="source 'guess' is not one of seed, practice"):
        store.add_label("light_on", first.id, 1, 1, "guess")
    store.create_action("light_off", **SWITCH, seed=(0, 0, 0))
    with pytest.raises(LearnerStoreError, match=f"scan {first.id} is not a scan of action 'light_off'"):
        store.add_label("light_off", first.id, 1, 1, "practice")
    with pytest.raises(LearnerStoreError, match="no scan 999"):
        store.add_label("light_on", 999, 1, 1, "practice")
    assert store.label_count("light_on") == 7


def test_pca_bases_round_trip_bit_exact_in_their_own_dtypes(store: LearnerStore):
    rng = np.random.default_rng(2)
    basis = PcaBasis(mean=rng.normal(size=11_532), scale=rng.uniform(0.5, 2, 11_532),
                     components=rng.normal(size=(50, 11_532)).astype(np.float32),
                     low=-rng.uniform(size=50), high=rng.uniform(size=50))
    assert store.pca_basis("light_on") is None
    scan = store.add_scan("light_on", *candidates())
    saved = store.save_pca_basis("light_on", PcaBasis(basis.mean, basis.scale, basis.components, basis.low,
                                                      basis.high, fitted_on_scan=scan.id))
    assert saved.version == 1 and saved.fitted_on_scan == scan.id
    loaded = store.pca_basis("light_on")
    for name in ("mean", "scale", "components", "low", "high"):
        assert bits(getattr(loaded, name)) == bits(getattr(basis, name)), name
    assert loaded.components.dtype == np.float32 and loaded.mean.dtype == np.float64
    second = store.save_pca_basis("light_on", PcaBasis(basis.mean[:4], basis.scale[:4], basis.components[:2, :4]))
    assert second.version == 2 and second.low is None and store.pca_basis("light_on").version == 2
    assert bits(store.pca_basis("light_on", 1).components) == bits(basis.components)
    reduced = store.add_scan("light_on", candidates(dim=2)[0], candidates(dim=2)[1], basis_version=2)
    assert reduced.basis_version == 2
    with pytest.raises(LearnerStoreError, match=r"mean must have shape \(4,\)"):
        store.save_pca_basis("light_on", PcaBasis(basis.mean[:5], basis.scale[:4], basis.components[:2, :4]))
    with pytest.raises(LearnerStoreError, match="float32 or float64"):
        store.save_pca_basis("light_on", PcaBasis(basis.mean[:4], basis.scale[:4],
                                                  basis.components[:2, :4].astype(np.float16)))
    with pytest.raises(LearnerStoreError, match="no PCA basis version 3: it has 1, 2"):
        store.pca_basis("light_on", 3)


def test_classifiers_are_records_rebuilt_from_their_labels_not_stored_models(store: LearnerStore):
    scan = store.add_scan("light_on", *candidates())
    for i in range(6):
        store.add_label("light_on", scan.id, i, 1 if i % 2 else -1, "practice")
    assert store.classifier("light_on") is None
    first = store.record_classifier("light_on", hyperparameters={"gamma": 0.5, "C": 0.5}, trained_on_labels=4)
    second = store.record_classifier("light_on", hyperparameters={"gamma": 0.3, "C": 2.0, "C_positive": 1.5},
                                     trained_on_labels=6)
    assert (first.version, second.version, first.kind) == (1, 2, "rbf_svm")
    assert store.classifier("light_on") == second and store.classifier("light_on", 1) == first
    assert store.classifiers("light_on") == [first, second]
    assert second.hyperparameters == {"gamma": 0.3, "C": 2.0, "C_positive": 1.5}
    rebuilt = store.dataset("light_on", up_to=first.trained_on_labels)      # what version 1 was trained on
    assert rebuilt.labels.tolist() == [-1, 1, -1, 1]
    with pytest.raises(LearnerStoreError, match="has 6 labels: a classifier cannot be trained on 7"):
        store.record_classifier("light_on", hyperparameters={"gamma": 0.5, "C": 0.5}, trained_on_labels=7)
    with pytest.raises(LearnerStoreError, match="hyperparameter gamma must be a number above 0"):
        store.record_classifier("light_on", hyperparameters={"C": 0.5}, trained_on_labels=1)
    with pytest.raises(LearnerStoreError, match="no classifier version 5"):
        store.classifier("light_on", 5)


def test_practice_poses_and_history_round_trip(store: LearnerStore):
    poses = [store.add_practice_pose("light_on", (float(i), -1.0, 0.25 * i)) for i in range(4)]
    assert [p.order for p in poses] == [1, 2, 3, 4] and poses[2].pose == (2.0, -1.0, 0.5)
    done = store.finish_practice_pose("light_on", 2, "converged")
    assert done.finished == "converged" and store.practice_poses("light_on")[1] == done
    assert store.finish_practice_pose("light_on", 2, None).finished is None
    with pytest.raises(LearnerStoreError, match="no practice pose 5: it has 1..4"):
        store.finish_practice_pose("light_on", 5, "converged")
    scan = store.add_scan("light_on", *candidates())
    store.add_label("light_on", scan.id, 0, 1, "practice")
    store.record_history("light_on", margin=12, stamp=1.0, detail={"pose": 1})
    assert store.stopped("light_on") is None
    store.add_label("light_on", scan.id, 1, -1, "practice")
    stop = store.record_history("light_on", margin=0, stop_reason="converged", stamp=2.0)
    history = store.history("light_on")
    assert [(h.labels, h.margin, h.stop_reason, h.stamp) for h in history] == [(1, 12, None, 1.0),
                                                                              (2, 0, "converged", 2.0)]
    assert history[0].detail == {"pose": 1} and store.stopped("light_on") == stop == history[-1]
    assert store.history("light_on", limit=1) == [stop]


# -- schema and integrity --------------------------------------------------------------------

def test_a_newer_schema_or_a_foreign_database_is_refused_naming_the_file(store: LearnerStore):
    path = store.path
    store.close()
    with sqlite3.connect(path) as db:
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (str(SCHEMA_VERSION + 1),))
    with pytest.raises(LearnerStoreError) as refused:
        LearnerStore("default")
    assert str(refused.value) == (f"the learner database {path} has schema {SCHEMA_VERSION + 1}, newer than this "
                                  f"ROSCo's {SCHEMA_VERSION}: update ROSCo, or move the database away")
    other = path.parent.parent / "elsewhere" / DATABASE_FILE
    other.parent.mkdir()
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE notes (text TEXT)")
    with pytest.raises(LearnerStoreError, match=f"{other} is not a learner database .*notes"):
        LearnerStore("elsewhere")
    other.write_bytes(b"not a database at all" * 100)
    with pytest.raises(LearnerStoreError, match=f"the learner database {other} cannot be used"):
        LearnerStore("elsewhere")


def test_a_schema_1_database_is_upgraded_in_place_and_its_actions_keep_the_margin_rule(store: LearnerStore):
    path = store.path
    store.close()
    with sqlite3.connect(path) as db:       # as ROSCo wrote it before actions had a query
        db.execute("ALTER TABLE actions DROP COLUMN query")
        db.execute("UPDATE meta SET value = '1' WHERE key = 'schema'")
    with LearnerStore("default") as upgraded:
        assert upgraded.action("light_on").query == "active"
        assert upgraded.action("light_on").complement == "light_off"
        upgraded.create_action("light_on_random", **SWITCH, seed=(0, 0, 0), query="random")
        assert upgraded.action("light_on_random").query == "random"
    with sqlite3.connect(path) as db:
        assert db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()[0] == str(SCHEMA_VERSION)


def test_an_unknown_query_is_refused_with_the_known_ones(store: LearnerStore):
    with pytest.raises(LearnerStoreError, match="query 'smart' is not one of active, random"):
        store.create_action("light_off", **SWITCH, seed=(0, 0, 0), query="smart")


def test_readers_see_only_committed_rows(store: LearnerStore):
    scan = store.add_scan("light_on", *candidates())
    store.add_label("light_on", scan.id, 0, 1, "practice")
    writer = sqlite3.connect(store.path, isolation_level=None)
    writer.execute("BEGIN IMMEDIATE")
    writer.execute("INSERT INTO labels (action_id, n, scan_id, candidate, x, y, z, label, source, stamp, reading) "
                   "SELECT action_id, 2, scan_id, 1, 0, 0, 0, -1, 'practice', 0, '{}' FROM labels")
    with LearnerStore("default") as reader:
        assert reader.label_count("light_on") == 1 and len(reader.dataset("light_on").labels) == 1
    writer.execute("ROLLBACK")
    writer.close()
    assert store.check() == []


def test_vacuum_removes_orphan_images_and_interrupted_writes_but_keeps_referenced_and_young_ones(
        store: LearnerStore):
    scan = store.add_scan("light_on", *candidates(), images={"rgb.jpg": b"kept"})
    orphan = store.images / "light_on" / "20250101T000000-0123456789ab.rgb.jpg"    # file written, row never
    partial = store.images / "light_on" / ".20250101T000000-0123456789ab.rgb.jpg.x1y2z3.tmp"
    orphan.write_bytes(b"orphan")
    partial.write_bytes(b"orph")
    assert is_temporary(partial) and not is_temporary(orphan)
    assert store.vacuum_orphans() == []                  # young: maybe a scan another process is adding
    old = time.time() - 3600
    for path in (orphan, partial):
        os.utime(path, (old, old))
    assert sorted(store.vacuum_orphans()) == sorted([orphan, partial])
    assert [p for p in store.images.rglob("*") if p.is_file()] == [store.image_path(scan.id, "rgb.jpg")]
    store.image_path(scan.id, "rgb.jpg").unlink()
    assert store.check() == [f"scan {scan.id}'s image {store.images / scan.images['rgb.jpg']} is missing"]


def test_write_file_atomically_replaces_the_whole_file_and_leaves_no_temporary(tmp_path: Path):
    path = tmp_path / "new" / "folder" / "image.png"
    write_file_atomically(path, b"first")
    write_file_atomically(path, b"second, longer")
    assert path.read_bytes() == b"second, longer" and os.listdir(path.parent) == ["image.png"]


# -- crash safety ----------------------------------------------------------------------------

KILLS = 24              # every one is made, however loaded the machine (a time cap made 11 of 20 on a busy host)


def read_line(proc: subprocess.Popen, timeout: float) -> str:
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        if not sel.select(timeout):
            raise AssertionError(f"child {proc.pid} printed nothing in {timeout:g} s")
    return proc.stdout.readline()


class Audit:
    """What the parent has checked so far: the label count only grows, files already verified."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.committed = 0
        self.checked_files: set[str] = set()
        self.orphans: set[str] = set()
        self.temporaries: set[str] = set()

    def verify(self) -> int:
        """Opens a fresh store and checks everything a label and a scan hold; returns the label count."""
        with LearnerStore("default", root=self.root) as store:
            assert store.check(images=True) == []          # integrity_check "ok", foreign keys, image sizes
            with sqlite3.connect(store.path) as db:
                assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
                assert db.execute("SELECT count(*) FROM labels l LEFT JOIN scans s ON s.id = l.scan_id "
                                  "WHERE s.id IS NULL").fetchone()[0] == 0
            if child.ACTION not in {a.name for a in store.actions()}:
                assert self.committed == 0
                return 0
            labels = store.labels(child.ACTION)
            count = len(labels)
            assert count >= self.committed, "a committed label was lost"
            assert [label.n for label in labels] == list(range(1, count + 1))
            scans = store.scans(child.ACTION)
            needed = math.ceil(count / child.PER_SCAN)
            assert len(scans) == needed or (len(scans) == needed + 1 and count % child.PER_SCAN == 0)
            arrays = [child.scan_arrays(s) for s in range(len(scans))]
            for s, scan in enumerate(scans):
                assert (scan.stamp, scan.candidates, scan.feature_dim) == (s, child.PER_SCAN, child.FEATURE_DIM)
                assert scan.practice_pose == s % child.PRACTICE_POSES + 1 and list(scan.images) == ["rgb.jpg"]
            for s in range(max(0, len(scans) - 2), len(scans)):   # the newest ones: the others were checked
                positions, features = store.candidates(scans[s].id)
                assert bits(positions) == bits(arrays[s][0]) and bits(features) == bits(arrays[s][1])
            for label in labels:
                want = child.label_of(label.n)
                assert (label.scan, label.candidate, label.label, label.source, label.reading, label.stamp) == (
                    scans[want["scan"]].id, want["candidate"], want["label"], want["source"], want["reading"],
                    want["stamp"])
                assert label.point == tuple(float(v) for v in arrays[want["scan"]][0][want["candidate"]])
            data = store.dataset(child.ACTION)
            assert data.features.shape == ((count, child.FEATURE_DIM) if count else (0, 0))
            assert data.positions.shape == (count, 3)
            if count:
                expected = np.stack([arrays[child.label_of(n)["scan"]][1][child.label_of(n)["candidate"]]
                                     for n in range(1, count + 1)])
                assert bits(data.features) == bits(expected)
            assert data.labels.tolist() == [child.label_of(n)["label"] for n in range(1, count + 1)]
            # A scan and its practice pose's visit count are one transaction; so are a label and
            # the pose's labels_this_view.
            poses = store.practice_poses(child.ACTION)
            assert sum(p.visits for p in poses) == len(scans)
            if scans:
                last = scans[-1]
                assert poses[last.practice_pose - 1].labels_this_view == sum(l.scan == last.id for l in labels)
            marks = [h.labels for h in store.history(child.ACTION)]
            assert marks == sorted(set(marks)) and all(m % 25 == 0 and 0 < m <= count for m in marks)
            self.check_images(store, {scan.images["rgb.jpg"] for scan in scans})
        self.committed = count
        return count

    def check_images(self, store: LearnerStore, referenced: set[str]) -> None:
        """Every image file is whole, referenced or not (a write interrupted leaves only a temporary)."""
        for path in store.images.rglob("*"):
            name = path.relative_to(store.images).as_posix()
            if not path.is_file() or name in self.checked_files:
                continue
            if is_temporary(path):
                self.temporaries.add(name)
                continue
            assert child.image_is_whole(path.read_bytes()), f"{name} is not whole"
            self.checked_files.add(name)
            if name not in referenced:
                self.orphans.add(name)


def test_a_learner_killed_at_random_moments_goes_on_from_its_last_committed_label(tmp_path: Path,
                                                                                   processes: Processes):
    root = tmp_path / "learning"
    seed = random.randrange(1 << 30)
    rng = random.Random(seed)
    audit = Audit(root)
    kills, advanced, before_ready, started = 0, 0, 0, time.monotonic()
    while kills < KILLS:
        proc = processes.python("-m", "tests.learning_store_child", "labels", "default", str(root), str(10 ** 6),
                                stdout=subprocess.PIPE, text=True)
        early = kills % 6 == 5      # now and then in the middle of opening: schema, action, practice poses
        if early:
            time.sleep(rng.uniform(0.0, 0.3))
        else:
            assert read_line(proc, 20.0) == f"ready {audit.committed}\n", f"seed {seed}: not from the last label"
            if kills % 3 == 0:      # a reader beside the running learner sees whole labels only
                with LearnerStore("default", root=root) as reader:
                    live = reader.labels(child.ACTION)
                    assert [label.n for label in live] == list(range(1, len(live) + 1))
            # In the middle of adding labels: once it committed one more, at a random moment after.
            # (On a loaded host a child is still starting when a fixed delay runs out.)
            with LearnerStore("default", root=root) as reader:
                assert wait_for(lambda: reader.label_count(child.ACTION) > audit.committed, 20.0), \
                    f"seed {seed}: the child added no label"
            time.sleep(rng.uniform(0.0, 0.06))
        assert proc.poll() is None, f"child ended by itself: {proc.returncode}"
        os.kill(proc.pid, signal.SIGKILL)           # this child only, by its pid
        proc.wait(timeout=10)
        before_ready += early and not proc.stdout.read()
        proc.stdout.close()
        kills += 1
        before = audit.committed
        advanced += audit.verify() > before
    elapsed = time.monotonic() - started
    assert advanced >= KILLS // 4, f"only {advanced} of {kills} kills came while labels were added (seed {seed})"

    # The last one runs to its end: it goes on from the last committed label and numbers on.
    until = audit.committed + 2 * child.PER_SCAN
    proc = processes.python("-m", "tests.learning_store_child", "labels", "default", str(root), str(until),
                            stdout=subprocess.PIPE, text=True)
    assert read_line(proc, 20.0) == f"ready {audit.committed}\n"
    assert proc.wait(timeout=20) == 0 and proc.stdout.read() == f"done {until}\n"
    proc.stdout.close()
    assert audit.verify() == until

    with LearnerStore("default", root=root) as store:
        referenced = {scan.images["rgb.jpg"] for scan in store.scans(child.ACTION)}
        removed = store.vacuum_orphans(min_age_s=0)
        assert {p.relative_to(store.images).as_posix() for p in removed} == audit.orphans | audit.temporaries
        assert {p.relative_to(store.images).as_posix() for p in store.images.rglob("*") if p.is_file()} == referenced
    print(f"\ncrash test (seed {seed}): {kills} kills ({before_ready} while opening, {advanced} after new labels) "
          f"in {elapsed:.1f} s, {audit.committed} labels committed, {len(referenced)} scans, "
          f"{len(audit.orphans)} orphan images, {len(audit.temporaries)} interrupted image writes")


def test_an_interrupted_atomic_write_leaves_the_old_file_or_the_new_one_never_a_part(tmp_path: Path,
                                                                                      processes: Processes):
    path = tmp_path / "images" / "big.rgb.jpg"
    rng = random.Random()
    for _ in range(8):
        proc = processes.python("-m", "tests.learning_store_child", "atomic", str(path), stdout=subprocess.PIPE,
                                text=True)
        assert read_line(proc, 20.0) == "ready\n"
        time.sleep(rng.uniform(0.0, 0.15))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        proc.stdout.close()
        data = path.read_bytes()
        assert len(data) == 8 << 20 and data in (b"\1" * (8 << 20), b"\2" * (8 << 20))
        for leftover in path.parent.iterdir():
            assert leftover == path or is_temporary(leftover)


def test_threads_share_one_store_each_on_its_own_connection(store: LearnerStore):
    """The learner answers its actions on several threads: every one of them can use the store
    (sqlite3 refuses a connection made on another thread), and close() ends them all."""
    errors: list[BaseException] = []

    def add_pose(i: int) -> None:
        try:
            store.add_practice_pose("light_on", (float(i), 0.0, 0.0))
        except BaseException as err:   # noqa: BLE001 - the assertion below reports it
            errors.append(err)
    threads = [threading.Thread(target=add_pose, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    assert sorted(p.pose[0] for p in store.practice_poses("light_on")) == [0.0, 1.0, 2.0, 3.0]
    store.close()
    with pytest.raises(LearnerStoreError, match="was closed"):
        store.actions()
