"""Motion-capture recordings: reading, gap filling, resampling, mapping onto a robot.

Two file formats are read:

* **C3D** (Vicon and other systems), through the ``c3d`` package. Point
  residuals below 0 mark frames where a marker was not seen; units come from
  ``POINT:UNITS``.
* **CSV**, for recordings from elsewhere: a header row, a ``time`` column in
  seconds, and three columns per marker named ``<marker>_x``, ``<marker>_y``,
  ``<marker>_z``. Empty or ``nan`` cells are gaps. Units are given by the caller.

Positions are returned in metres. ``map_to_workspace`` aligns a recording with a
robot's workspace the way the paper does: each axis is normalised by the
recording's extent along it and scaled to the robot workspace's extent.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

UNIT_SCALE = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


@dataclass
class Recording:
    """Marker positions of one recording.

    ``positions``: (frames, markers, 3) in metres, ``nan`` where not seen;
    ``valid``: (frames, markers) boolean; ``rate``: frames per second.
    """

    labels: list[str]
    positions: np.ndarray
    valid: np.ndarray
    rate: float
    source: str = ""
    units: str = "m"
    frames_expected: int | None = None  # what a C3D header promises (None: no promise)

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    @property
    def truncated(self) -> bool:
        """Whether the file ended before the frames its header promises (read with ``allow_truncated``)."""
        return self.frames_expected is not None and self.n_frames < self.frames_expected

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.n_frames) / self.rate

    def marker(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(positions (frames, 3), valid (frames,)) of one marker, by exact label."""
        if name not in self.labels:
            close = [label for label in self.labels if name.split(":")[-1].lower() in label.lower()]
            hint = f" (did you mean {close[:5]}?)" if close else ""
            raise ValueError(
                f"marker {name!r} not in {self.source or 'the recording'}{hint}; labels are: {', '.join(self.labels)}"
            )
        k = self.labels.index(name)
        return self.positions[:, k, :].copy(), self.valid[:, k].copy()


def _unit_scale(units: str, source: str) -> float:
    key = units.strip().lower()
    if key not in UNIT_SCALE:
        raise ValueError(f"{source}: unknown units {units!r}: expected one of {sorted(UNIT_SCALE)}")
    return UNIT_SCALE[key]


def load_c3d(path: str | Path, allow_truncated: bool = False) -> Recording:
    """Read every labelled 3-D point of a C3D file.

    A file that ends before the frames its header promises (a copy cut short)
    is an error that says how much was read: the ``c3d`` package only warns and
    returns the frames it got, which would be followed as if they were the
    recording. ``allow_truncated`` keeps them, and the recording says so
    (:attr:`Recording.truncated`).
    """
    import warnings

    import c3d

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"C3D file not found: {path}")
    with path.open("rb") as handle:
        try:
            reader = c3d.Reader(handle)
        except Exception as err:  # c3d raises bare ValueError/AssertionError on bad headers
            raise ValueError(f"{path} is not a readable C3D file ({err})") from None
        n_points = reader.point_used
        labels = [label.strip() for label in reader.point_labels][:n_points]
        units_param = reader.get("POINT:UNITS")
        units = units_param.string_value.strip() if units_param is not None else "mm"
        rate = float(reader.point_rate)
        expected = int(reader.header.last_frame) - int(reader.header.first_frame) + 1
        with warnings.catch_warnings():  # its end-of-file warning becomes the error below
            warnings.filterwarnings("ignore", message="reached end of file")
            frames = [points for _, points, _ in reader.read_frames()]
    if len(frames) < expected and not allow_truncated:
        raise ValueError(f"{path} is truncated: {len(frames)} of the {expected} frames its header promises could "
                         "be read; pass --allow-truncated to use them anyway")
    if not frames:
        raise ValueError(f"{path} holds no frames")
    data = np.asarray(frames, dtype=float)  # (frames, points, 5): x, y, z, residual, cameras
    valid = data[:, :, 3] >= 0
    positions = data[:, :, :3] * _unit_scale(units, str(path))
    positions[~valid] = np.nan
    return Recording(labels, positions, valid, rate, source=str(path), units=units, frames_expected=expected)


def load_csv(path: str | Path, units: str = "m") -> Recording:
    """Read a CSV recording (see the module docstring for its columns)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"CSV file not found: {path}")
    scale = _unit_scale(units, str(path))
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    if len(rows) < 3:
        raise ValueError(f"{path}: need a header row and at least two frames")
    header = [h.strip() for h in rows[0]]
    if "time" not in header:
        raise ValueError(f"{path}: no 'time' column (columns are {header})")
    markers = []
    for column in header:
        if column.endswith("_x") and column[:-2] + "_y" in header and column[:-2] + "_z" in header:
            markers.append(column[:-2])
    if not markers:
        raise ValueError(f"{path}: no marker columns; expected '<marker>_x', '<marker>_y', '<marker>_z'")

    def number(cell: str) -> float:
        cell = cell.strip()
        return float(cell) if cell and cell.lower() != "nan" else np.nan

    try:
        table = np.array([[number(c) for c in row] for row in rows[1:] if row], dtype=float)
    except ValueError as err:
        raise ValueError(f"{path}: non-numeric cell ({err})") from None
    if table.shape[1] != len(header):
        raise ValueError(f"{path}: rows have {table.shape[1]} cells, header has {len(header)}")
    times = table[:, header.index("time")]
    steps = np.diff(times)
    if np.any(~np.isfinite(times)) or np.any(steps <= 0):
        raise ValueError(f"{path}: 'time' must be finite and strictly increasing")
    rate = 1.0 / float(np.median(steps))
    positions = np.stack(
        [table[:, [header.index(f"{m}_{axis}") for axis in "xyz"]] for m in markers], axis=1
    ) * scale
    valid = np.all(np.isfinite(positions), axis=2)
    return Recording(markers, positions, valid, rate, source=str(path), units=units)


def load_recording(path: str | Path, units: str = "m", allow_truncated: bool = False) -> Recording:
    """C3D or CSV, by file extension (``allow_truncated``: see :func:`load_c3d`)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".c3d":
        return load_c3d(path, allow_truncated=allow_truncated)
    if suffix == ".csv":
        return load_csv(path, units=units)
    raise ValueError(f"{path}: unknown recording format {suffix!r}: expected .c3d or .csv")


def fill_gaps(positions: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Linear interpolation across frames where the marker was not seen.

    Gaps at the start or end hold the nearest seen position. A marker never seen
    is an error.
    """
    positions = np.asarray(positions, dtype=float)
    valid = np.asarray(valid, dtype=bool)
    if positions.ndim != 2 or positions.shape[1] != 3 or valid.shape != positions.shape[:1]:
        raise ValueError(f"expected positions (N, 3) and valid (N,), got {positions.shape} and {valid.shape}")
    if not valid.any():
        raise ValueError("the marker is missing in every frame")
    frames = np.arange(len(positions))
    filled = positions.copy()
    for axis in range(3):
        filled[:, axis] = np.interp(frames, frames[valid], positions[valid, axis])
    return filled


def resample(positions: np.ndarray, rate: float, new_rate: float) -> np.ndarray:
    """Linear resampling from ``rate`` to ``new_rate`` frames per second (same start and end)."""
    if rate <= 0 or new_rate <= 0:
        raise ValueError(f"rates must be > 0, got {rate} and {new_rate}")
    positions = np.asarray(positions, dtype=float)
    duration = (len(positions) - 1) / rate
    n_new = int(np.floor(duration * new_rate + 1e-9)) + 1
    old_t = np.arange(len(positions)) / rate
    new_t = np.arange(n_new) / new_rate
    return np.stack([np.interp(new_t, old_t, positions[:, axis]) for axis in range(3)], axis=1)


def map_to_workspace(
    points: np.ndarray, centre, half_extent, uniform: bool = False
) -> np.ndarray:
    """Align a trajectory with a robot workspace box by normalising its extents.

    Each axis of the recording is centred on the middle of its range and divided
    by its half-range (the "maximum workspace coordinates"), then multiplied by
    the robot box's half-extent on that axis. ``uniform=True`` uses one scale for
    all axes (the smallest), keeping the motion's shape.
    """
    points = np.asarray(points, dtype=float)
    centre, half_extent = np.asarray(centre, float), np.asarray(half_extent, float)
    low, high = points.min(axis=0), points.max(axis=0)
    middle = 0.5 * (low + high)
    half_range = np.maximum(0.5 * (high - low), 1e-9)
    scale = half_extent / half_range
    if uniform:
        scale = np.full(3, scale.min())
    return centre + (points - middle) * scale


def peak_speed(path: np.ndarray, rate: float) -> float:
    """Largest speed (m/s) between consecutive points of ``path`` sampled at ``rate`` per second."""
    path = np.asarray(path, dtype=float)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).max() * rate) if len(path) > 1 else 0.0


def hand_trajectory(
    path: str | Path, marker: str, control_rate: float, centre, half_extent, units: str = "m",
    uniform: bool = False, allow_truncated: bool = False, max_speed: float | None = None,
) -> dict:
    """The one-call pipeline of ``herd reach follow``: read, fill, resample, map.

    ``max_speed`` (m/s) slows the mapped motion down (time scaling: every frame of the
    recording lasts longer) until its peak speed is at most that, so that an arm with
    a lower speed limit than the hand's can follow the path exactly, only later;
    ``time_scale`` says by how much (1: unchanged), ``peak_speed_m_s`` what the mapped
    path reaches, and ``recording_peak_speed_m_s`` what it reached before the scaling.
    """
    if max_speed is not None and not (np.isfinite(max_speed) and max_speed > 0):
        raise ValueError(f"max_speed must be a positive speed in m/s, got {max_speed}")
    recording = load_recording(path, units=units, allow_truncated=allow_truncated)
    raw, valid = recording.marker(marker)
    filled = fill_gaps(raw, valid)
    resampled = resample(filled, recording.rate, control_rate)
    mapped = map_to_workspace(resampled, centre, half_extent, uniform=uniform)
    peak = speed = peak_speed(mapped, control_rate)
    scale = 1.0
    for _ in range(5):  # resampling at the new rate lands between the recorded frames: check and correct
        if max_speed is None or speed <= max_speed:
            break
        # The mapping only depends on the path's extent, which time scaling keeps, so map again at the slower rate.
        scale *= speed / max_speed
        resampled = resample(filled, recording.rate, control_rate * scale)
        mapped = map_to_workspace(resampled, centre, half_extent, uniform=uniform)
        speed = peak_speed(mapped, control_rate)
    return {
        "recording": recording,
        "gap_frames": int((~valid).sum()),
        "raw": filled,
        "resampled": resampled,
        "mapped": mapped,
        "time_scale": scale,
        "recording_peak_speed_m_s": peak,
        "peak_speed_m_s": speed,
    }
