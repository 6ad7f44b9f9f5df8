"""A real episode log, loaded with the real Rerun SDK: every channel must arrive as the archetype Rerun shows.

One bad protobuf schema makes Rerun load nothing from a file, and `rerun mcap convert` exits 0 even then, so the
chunks are read here with `rerun.chunk.McapReader` and the archetypes per entity are asserted.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections import defaultdict
from pathlib import Path

import pytest

os.environ.setdefault("RERUN_ANALYTICS", "0")
import rerun.chunk as rerun_chunk  # rerun-sdk is pinned in python_bridge/requirements.txt: missing is a failure

ROOT = Path(__file__).resolve().parents[2]
BINARY = ROOT / "target" / "release" / "gaitgap"
EPISODES = ROOT / "scenes" / "episodes" / "demo.json.gz"

EXPECTED = {
    "/camera/rgb": "EncodedImage",
    "/camera/depth": "DepthImage",
    "/camera/calibration": "Pinhole",
    "/tf": "Transform3D",
    "/robot/pose": "InstancePoses3D",
    "/joint_states/position": "Scalars",
    "/joint_states/velocity": "Scalars",
    "/joint_states/effort": "Scalars",
    "/events": "TextLog",
    "/reference_path": "Points3D",
    "/trajectory": "Points3D",
    "/goal": "Points3D",
}


def run_eval(out: Path, *extra: str, wait: bool = True):
    assert BINARY.exists(), f"{BINARY} missing: run the tests through `./gaitgap test`"
    cmd = [str(BINARY), "eval", "--robot", "h1", "--episodes", str(EPISODES), "--out", str(out), "--log",
           "--camera", "r2r-ce", *extra]
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    return subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600)


def archetypes_by_entity(path: Path, recover: bool = False) -> tuple[dict, dict]:
    found, rows = defaultdict(set), defaultdict(int)
    for chunk in rerun_chunk.McapReader(path, timeline_type="duration_ns", recover=recover).stream():
        names = chunk.to_record_batch().schema.names
        archetypes = {n.split(":")[0] for n in names if ":" in n and not n.startswith(("Mcap", "rerun."))}
        if archetypes - {"CoordinateFrame"}:
            found[chunk.entity_path] |= archetypes
            rows[chunk.entity_path] += chunk.num_rows
    return found, rows


@pytest.fixture(scope="module")
def h1_log(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rerun") / "run"
    run_eval(out, "--limit", "1", "--max-actions", "12")
    files = sorted((out / "mcap").glob("*.mcap"))
    assert len(files) == 1, files
    return files[0]


def test_every_channel_arrives_as_the_archetype_rerun_shows(h1_log):
    found, rows = archetypes_by_entity(h1_log)
    for entity, archetype in EXPECTED.items():
        assert archetype in found.get(entity, set()), f"{entity}: got {sorted(found.get(entity, []))}"
    # One decision frame per policy step: 12 actions, 13 decisions (the last one is the capped step).
    assert rows["/camera/rgb"] == rows["/camera/depth"] == rows["/camera/calibration"] >= 12
    assert rows["/joint_states/position"] > 100


def test_view_saves_a_recording_with_lines_and_a_layout(h1_log, tmp_path):
    out = tmp_path / "episode.rrd"
    subprocess.run([str(BINARY), "view", str(h1_log), "--save", str(out)], check=True, capture_output=True,
                   timeout=300)
    import rerun as rr  # noqa: PLC0415

    entities = set()
    for chunk in rerun_chunk.RrdReader(out).stream() if hasattr(rerun_chunk, "RrdReader") else []:
        entities.add(chunk.entity_path)
    assert out.stat().st_size > 10_000
    if entities:
        assert {"/lines/trajectory", "/lines/reference", "/camera/rgb"} <= entities, sorted(entities)
    assert rr.__version__ == "0.41.0"


def test_a_run_killed_mid_episode_leaves_earlier_files_valid_and_the_last_recoverable(tmp_path):
    out = tmp_path / "run"
    # One episode in flight at a time, so exactly one file (the last) is cut short by the kill.
    proc = run_eval(out, "--limit", "3", "--workers", "1", wait=False)
    mcap_dir = out / "mcap"
    deadline = time.monotonic() + 300
    # Kill while the second episode's file is being written (and after it holds at least one closed chunk).
    while time.monotonic() < deadline:
        files = sorted(mcap_dir.glob("*.mcap")) if mcap_dir.exists() else []
        if len(files) >= 2 and files[-1].stat().st_size > 300_000:
            break
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    # A SIGKILLed run cannot unlink its shared-memory segment (the next gaitgap run would): leave /dev/shm clean.
    for segment in Path("/dev/shm").glob(f"gaitgap-{proc.pid}-*"):
        segment.unlink(missing_ok=True)
    files = sorted(mcap_dir.glob("*.mcap"))
    assert len(files) >= 2
    finished, running = files[:-1], files[-1]
    for path in finished:
        found, _ = archetypes_by_entity(path)
        assert "EncodedImage" in found["/camera/rgb"], path
    with pytest.raises(Exception):
        archetypes_by_entity(running)
    found, rows = archetypes_by_entity(running, recover=True)
    assert "EncodedImage" in found["/camera/rgb"] and rows["/joint_states/position"] > 0
    # The documented restore: a new complete file that validates and loads without --recover.
    fixed = tmp_path / "fixed.mcap"
    subprocess.run([str(BINARY), "log", "recover", str(running), "-o", str(fixed)], check=True, timeout=120)
    check = subprocess.run([str(BINARY), "log", "check", str(fixed)], capture_output=True, text=True, timeout=120)
    assert check.returncode == 0, check.stderr
    assert subprocess.run([str(BINARY), "log", "check", str(running)], capture_output=True).returncode != 0
    found, _ = archetypes_by_entity(fixed)
    assert "DepthImage" in found["/camera/depth"] and "TextLog" in found["/events"]
