"""Registry of DexYCB scenes: the embedded (synthetic) ones shipped with the package, or a user's sequence.

A scene is one grasp demonstration plus what a task needs from it: the object
(a robosuite object factory), the sequence in DexYCB's layout, and its state
trajectories (``retargeted_states.npz`` from ``herd retarget``; for synthetic
scenes also ``true_states.npz``). Embedded scenes live under
``herd_robosuite/tasks/data/demos/<scene>/`` and are named
``<ycb_class>_synthetic``; any other argument is taken as the path of a DexYCB
sequence folder (``<root>/<subject>/<YYYYMMDD_HHMMSS>``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from herd_robosuite.demos.dexycb.loader import DEFAULT_FPS, DexYCBFormatError, DexYCBSequence, load_sequence
from herd_robosuite.demos.dexycb.schema import ycb_class_of_id
from herd_robosuite.demos.state_trajectory import StateTrajectory, load_state_trajectory
from herd_robosuite.tasks.objects.ycb import EMBEDDED_YCB, make_ycb_object

DEMO_ROOT = Path(__file__).resolve().parent / "data" / "demos"
SYNTHETIC_SUFFIX = "_synthetic"
RETARGETED_STATES = "retargeted_states.npz"
TRUE_STATES = "true_states.npz"


@dataclass(frozen=True)
class Scene:
    """One demonstration scene."""

    name: str
    ycb_class: str
    sequence_dir: Path
    dataset_root: Path
    synthetic: bool
    mano_side: str = "right"  # the recorded hand; a left hand's task runs the mirrored scene

    @property
    def states_path(self) -> Path:
        """Retargeted state trajectory (hand qpos, mount, object pose per frame)."""
        return self.sequence_dir / RETARGETED_STATES

    @property
    def true_states_path(self) -> Path | None:
        path = self.sequence_dir / TRUE_STATES
        return path if path.is_file() else None

    @property
    def embedded_object(self) -> bool:
        return self.synthetic and self.ycb_class in EMBEDDED_YCB

    def load_sequence(self, fps: float = DEFAULT_FPS) -> DexYCBSequence:
        return load_sequence(self.sequence_dir, self.dataset_root, fps=fps)

    def load_states(self, which: str = "retargeted") -> StateTrajectory:
        """``which`` = "retargeted" (what a task should use) or "true" (synthetic scenes only)."""
        if which == "retargeted":
            path = self.states_path
            if not path.is_file():
                raise FileNotFoundError(f"{path}: not retargeted yet; run `herd retarget {self.sequence_dir}`")
            return load_state_trajectory(path)
        if which == "true":
            if self.true_states_path is None:
                raise FileNotFoundError(f"scene {self.name} has no true states (only synthetic scenes do)")
            return load_state_trajectory(self.true_states_path)
        raise ValueError(f"which must be 'retargeted' or 'true', got {which!r}")

    def make_object(self, name: str | None = None, **kwargs):
        """The scene's robosuite object: the embedded primitive, or the sequence's mesh (mirrored for a left hand).

        The embedded primitives are symmetric under the mirror; a mesh is reflected
        (:mod:`herd_robosuite.demos.dexycb.mirror`), as the retargeted states of a left hand are.
        """
        if self.embedded_object:
            return make_ycb_object(self.ycb_class, name, **kwargs)
        mesh = self.dataset_root / "models" / self.ycb_class / "textured_simple.obj"
        if self.mano_side == "left":
            from herd_robosuite.demos.dexycb.mirror import mirror_mesh
            from herd_robosuite.tasks.objects.mesh_object import load_mesh

            mesh = mirror_mesh(load_mesh(mesh))
        return make_ycb_object(self.ycb_class, name, mesh_path=mesh, **kwargs)

    def describe(self) -> dict:
        spec = EMBEDDED_YCB.get(self.ycb_class)
        return {
            "name": self.name,
            "ycb_class": self.ycb_class,
            "synthetic": self.synthetic,
            "object": (
                {"shape": spec.shape, "size_m": list(spec.size_m), "mass_kg": spec.mass_kg}
                if self.embedded_object else {"mesh": str(self.dataset_root / "models" / self.ycb_class / "textured_simple.obj")}
            ),
            "sequence_dir": str(self.sequence_dir),
            "demo": str(self.sequence_dir),
            "states": str(self.states_path) if self.states_path.is_file() else None,
            "true_states": str(self.true_states_path) if self.true_states_path else None,
        }


def _embedded(folder: Path) -> Scene | None:
    metas = sorted(folder.glob("*/*/meta.yml"))
    if not folder.name.endswith(SYNTHETIC_SUFFIX) or len(metas) != 1:
        return None
    return Scene(folder.name, folder.name[: -len(SYNTHETIC_SUFFIX)], metas[0].parent, folder, True)


def list_scenes() -> list[Scene]:
    """The embedded scenes, sorted by name."""
    if not DEMO_ROOT.is_dir():
        return []
    return [s for s in (_embedded(f) for f in sorted(DEMO_ROOT.iterdir()) if f.is_dir()) if s is not None]


def scene_names() -> list[str]:
    return [s.name for s in list_scenes()]


def get_scene(name_or_path: str | Path | Scene) -> Scene:
    """An embedded scene by name (e.g. ``008_pudding_box_synthetic``) or a DexYCB sequence folder (a ``Scene`` as is)."""
    if isinstance(name_or_path, Scene):
        return name_or_path
    for scene in list_scenes():
        if scene.name == str(name_or_path):
            return scene
    path = Path(name_or_path)
    if (path / "meta.yml").is_file():
        import yaml

        with open(path / "meta.yml") as f:
            meta = yaml.safe_load(f) or {}
        try:
            ycb_class = ycb_class_of_id(meta["ycb_ids"][meta["ycb_grasp_ind"]])
        except (KeyError, IndexError, TypeError, ValueError) as err:
            raise DexYCBFormatError(path / "meta.yml", "ycb_ids", f"cannot tell the grasped object ({err})") from err
        sides = meta.get("mano_sides")
        side = sides[0] if isinstance(sides, list) and len(sides) == 1 and sides[0] in ("right", "left") else "right"
        return Scene(f"{path.parent.name}/{path.name}", ycb_class, path, path.parent.parent, bool(meta.get("synthetic")),
                     mano_side=side)
    raise ValueError(f"{name_or_path!r} is neither an embedded scene ({scene_names()}) nor a DexYCB sequence folder with meta.yml")
