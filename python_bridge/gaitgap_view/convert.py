"""MCAP episode log -> Rerun recording.

Rerun's own MCAP loader decodes every channel gaitgap writes (images, depth, calibration, transforms, poses, joint
states, events, point sets). Two things no MCAP schema can express are added here: the trajectory and the
reference path drawn as lines on the floor (`/lines/trajectory` grows with time, `/lines/reference` is static), and
a marker at the robot's position. A blueprint lays out camera, depth, the 3D view, joint plots and the event log.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("RERUN_ANALYTICS", "0")

import rerun as rr  # noqa: E402
import rerun.blueprint as rrb  # noqa: E402
from rerun.chunk import McapReader  # noqa: E402

TIMELINE = "message_log_time"
WORLD_FRAME = "world"
TRAJECTORY_COLOUR = [230, 120, 20]
REFERENCE_COLOUR = [40, 160, 60]


def blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="/camera/rgb", name="camera"),
                rrb.Spatial2DView(origin="/camera/depth", name="depth"),
            ),
            rrb.Spatial3DView(
                origin="/",
                name="path vs reference",
                contents=["/lines/**", "/goal/**", "/reference_path/**", "/robot/**", "/scene/**"],
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/joint_states/position", name="joint position (rad)"),
                rrb.TimeSeriesView(origin="/joint_states/effort", name="joint torque (N·m)"),
                rrb.TextLogView(origin="/events", name="events"),
            ),
            column_shares=[1, 2, 1.3],
        ),
        rrb.TimePanel(timeline=TIMELINE),
        collapse_panels=True,
    )


def _positions(reader: McapReader, entity: str):
    """(log time [ns], [[x, y, z], ...]) of every point-cloud message on `entity`."""
    out = []
    for chunk in reader.stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "Points3D:positions" not in names or TIMELINE not in names:
            continue
        times = batch.column(TIMELINE).cast("int64").to_pylist()
        for t, points in zip(times, batch.column("Points3D:positions").to_pylist()):
            out.append((t, points or []))
    out.sort(key=lambda item: item[0])
    return out


def convert(path: Path, recording: rr.RecordingStream, recover: bool) -> dict:
    """Sends the file's chunks and the derived lines into `recording`; returns counts for the report."""
    reader = McapReader(path, timeline_type="duration_ns", recover=recover)
    recording.send_chunks(reader.stream())
    reference = _positions(reader, "/reference_path")
    trajectory = _positions(reader, "/trajectory")
    # gaitgap's channels are all in the `world` frame of /tf; the derived entities must say so too, or the 3D view
    # (whose target frame is `world`) finds no transform path to them.
    for entity in ("/lines/reference", "/lines/trajectory", "/robot/position"):
        recording.log(entity, rr.CoordinateFrame(WORLD_FRAME), static=True)
    if reference:
        recording.log("/lines/reference", rr.LineStrips3D([reference[-1][1]], colors=[REFERENCE_COLOUR], radii=0.04),
                      static=True)
    # The base moves ~0.3-1 m above the floor; the line is drawn on the floor so it compares with the reference.
    floor_z = reference[-1][1][0][2] if reference and reference[-1][1] else 0.0
    for t, points in trajectory:
        points = [[x, y, floor_z] for x, y, _ in points]
        recording.set_time(TIMELINE, duration=t * 1e-9)
        if len(points) >= 2:
            recording.log("/lines/trajectory", rr.LineStrips3D([points], colors=[TRAJECTORY_COLOUR], radii=0.03))
        if points:
            recording.log("/robot/position", rr.Points3D([points[-1]], colors=[TRAJECTORY_COLOUR], radii=0.12))
    return {"reference_points": len(reference[-1][1]) if reference else 0, "trajectory_messages": len(trajectory)}


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="gaitgap view", description=__doc__)
    parser.add_argument("files", nargs="+", type=Path, help="MCAP episode logs")
    parser.add_argument("--save", type=Path, help="write this .rrd (one file) or folder of .rrd files instead of "
                        "opening the viewer")
    parser.add_argument("--recover", action="store_true", help="read files without a summary (a killed run)")
    args = parser.parse_args(argv)
    for path in args.files:
        if not path.is_file():
            print(f"gaitgap view: {path}: no such file", flush=True)
            return 2
    save_dir = args.save if args.save is not None and (len(args.files) > 1 or args.save.is_dir()) else None
    if save_dir is not None:
        save_dir.mkdir(parents=True, exist_ok=True)
    for i, path in enumerate(args.files):
        recording = rr.RecordingStream("gaitgap", recording_id=path.stem)
        if args.save is None:
            recording.spawn(default_blueprint=blueprint())
        else:
            out = save_dir / f"{path.stem}.rrd" if save_dir is not None else args.save
            recording.save(out, default_blueprint=blueprint())
        try:
            counts = convert(path, recording, args.recover)
        except Exception as err:  # noqa: BLE001 - Rerun raises plain exceptions for unreadable files
            hint = "" if args.recover else " (a log of a killed run? add --recover)"
            print(f"gaitgap view: {path}: {err}{hint}", flush=True)
            return 1
        recording.flush()
        target = "viewer" if args.save is None else str(out)
        print(f"{path} -> {target}: {counts['trajectory_messages']} trajectory messages, "
              f"{counts['reference_points']} reference points", flush=True)
        recording.disconnect()
    return 0
