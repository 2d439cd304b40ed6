"""Pictures of reach runs: following plots, frame strips and GIFs (matplotlib, Agg)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_following(result: dict, path: str | Path, title: str = "") -> Path:
    """Target vs fingertip per axis, tracking error and clearance over time."""
    path = Path(path)
    dt, settle = result["control_dt"], result["settle_steps"]
    t = (np.arange(len(result["target"])) - settle) * dt
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for axis, name in enumerate("xyz"):
        line, = axes[0].plot(t, result["target"][:, axis], "--", label=f"hand {name}")
        axes[0].plot(t, result["fingertip"][:, axis], color=line.get_color(), label=f"fingertip {name}")
    axes[0].set_ylabel("position (m)")
    axes[0].legend(ncol=3, fontsize=7)
    axes[1].plot(t[settle:], 100 * result["tracking_error"], color="k", label="policy")
    if "reference_tracking_error" in result:
        axes[1].plot(t[settle:], 100 * result["reference_tracking_error"], color="tab:green", lw=0.9,
                     label="reference (straight at the target, joint-speed limited)")
        axes[1].legend(fontsize=7)
    axes[1].set_ylabel("tracking error (cm)")
    radius = result["figures"]["obstacle_radius_cm"]
    axes[2].plot(t, 100 * result["clearance"], color="tab:blue", label="arm to obstacle centre")
    axes[2].axhline(radius, color="tab:red", ls=":", label="obstacle radius")
    shielded = result.get("shielded", np.zeros(0, dtype=bool))
    if shielded.any():
        axes[2].plot(t[shielded], 100 * result["clearance"][shielded], "o", color="tab:orange", ms=3,
                     label="action changed by the shield")
    axes[2].set_ylabel("clearance (cm)")
    axes[2].set_xlabel("time from the recording's start (s)")
    axes[2].legend(fontsize=7)
    for ax in axes:
        ax.axvline(0.0, color="0.6", lw=0.8)
        ax.grid(alpha=0.3)
    f = result["figures"]
    reference = (f" (reference {f['reference']['mean_tracking_error_cm']} cm, ratio {f['reference_ratio']})"
                 if "reference" in f else "")
    fig.suptitle(f"{title}: mean {f['mean_tracking_error_cm']} cm{reference}, max {f['max_tracking_error_cm']} cm, "
                 f"min clearance {f['min_clearance_cm']} cm", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def save_frames(frames: list[np.ndarray], out: Path, fps: int = 4, strip_count: int = 6) -> dict:
    """A frame strip PNG (``strip_count`` evenly spaced frames) and an animated GIF of all frames."""
    import imageio.v3 as iio

    out = Path(out)
    picks = np.linspace(0, len(frames) - 1, min(strip_count, len(frames))).round().astype(int)
    strip = np.concatenate([frames[i] for i in picks], axis=1)
    strip_path, gif_path = out / "frames.png", out / "following.gif"
    iio.imwrite(strip_path, strip)
    iio.imwrite(gif_path, np.stack(frames), duration=1000 / max(fps, 1), loop=0)
    return {"frame_strip": str(strip_path), "video": str(gif_path)}
