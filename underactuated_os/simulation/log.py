"""The simulation log: every sample of a run, saved to .npz and .csv atomically."""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import InvalidArgumentType, LogFileError
from ..io import atomic_path

__all__ = ["SimulationLog"]

_ARRAYS = ("t", "q", "v", "tau", "p", "x_des", "xd_des", "error", "measure", "brake", "mode", "saturated",
           "tau_applied")


@dataclass
class SimulationLog:
    """Samples of a closed-loop run, one row per control step (plus the final state).

    Attributes:
        t: time [s], shape (N,).
        q: configuration, shape (N, nq).
        v: joint velocities, shape (N, nv).
        tau: torques of the active joints applied from this sample to the next [N m], shape (N, r).
        p: operational components (all of them, the controller's coordinates), shape (N, k).
        x_des, xd_des: reference of the active components, shape (N, r).
        error: x_des - x of the active components, shape (N, r).
        measure: dynamic-singularity measure (NaN while the brakes are on), shape (N,).
        brake: passive brakes physically engaged, shape (N,) bool.
        mode: controller mode per sample ("braked", "operational", ...), shape (N,) str.
        saturated: the torque limit (``torque_limit=`` or the URDF's effort limits) clipped this sample's torque,
            shape (N,) bool; ``meta["saturated_samples"]`` counts them.
        tau_applied: with a :class:`~.hardware.Hardware` (``simulate(hardware=...)``), the mean torque the plant
            got from this sample to the next (delay, lag, noise, perturbation and motor limit applied) [N m], shape
            (N, r), NaN on the last sample (never applied); empty, shape (0, r), without hardware.
        joint_names, active_joints, component_names, active_components: names.
        events: list of dicts with at least ``t`` and ``kind`` (brake commands and changes, singularity events,
            mode switches, stop reasons).
        meta: free JSON-serializable data (robot name, gains, settings).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    p: np.ndarray
    x_des: np.ndarray
    xd_des: np.ndarray
    error: np.ndarray
    measure: np.ndarray
    brake: np.ndarray
    mode: np.ndarray
    saturated: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    tau_applied: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    joint_names: list[str] = field(default_factory=list)
    active_joints: list[str] = field(default_factory=list)
    component_names: list[str] = field(default_factory=list)
    active_components: list[str] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def empty(cls, plant, supervisor, n: int, meta: dict) -> SimulationLog:
        """A log of n zero rows for a run of ``plant`` driven by ``supervisor`` (its coordinates name the columns)."""
        r, k = plant.n_active, len(supervisor.coords.names)
        return cls(
            t=np.zeros(n), q=np.zeros((n, plant.nq)), v=np.zeros((n, plant.nv)), tau=np.zeros((n, r)),
            p=np.zeros((n, k)), x_des=np.zeros((n, r)), xd_des=np.zeros((n, r)), error=np.zeros((n, r)),
            measure=np.full(n, np.nan), brake=np.zeros(n, dtype=bool), mode=np.empty(n, dtype="<U16"),
            saturated=np.zeros(n, dtype=bool), tau_applied=np.zeros((0, r)), joint_names=list(plant.joint_names),
            active_joints=list(plant.active_joints),
            component_names=list(supervisor.coords.names), active_components=list(supervisor.active),
            meta={"plant": plant.name, "plant_urdf": None if plant.urdf_path is None else str(plant.urdf_path),
                  "plant_locked": dict(plant.locked), "plant_tip": plant.tip,
                  "controller_model": supervisor.robot.name,
                  "plant_payloads_kg": [p.mass for p in plant.payloads], **meta},
        )

    def record(self, i: int, t: float, q, v, tau, out, brake: bool, saturated: bool = False) -> None:
        """Fill row i from the state, the applied torque (``saturated``: clipped by the limit) and a supervisor's
        step output.
        """
        self.t[i], self.q[i], self.v[i], self.tau[i], self.saturated[i] = t, q, v, tau, saturated
        self.p[i], self.x_des[i], self.xd_des[i], self.error[i] = out.p, out.x_des, out.xd_des, out.error
        self.measure[i], self.mode[i], self.brake[i] = out.measure, out.mode, brake

    def attach_to(self, error: Exception, t: float, n: int) -> None:
        """Record a run-ending error as an event and give it the log of the run so far (``error.log``, n rows)."""
        self.events.append({"t": t, "kind": "error", "error": type(error).__name__, "message": str(error)})
        error.log = self.truncated(n)

    def truncated(self, n: int) -> SimulationLog:
        """Cut the log to its first n rows, in place; returns it."""
        for name in _ARRAYS:
            setattr(self, name, getattr(self, name)[:n])
        return self

    def component(self, name: str) -> np.ndarray:
        """Time series of one operational component, shape (N,)."""
        if name not in self.component_names:
            from ..exceptions import ComponentNotFound

            raise ComponentNotFound(name, self.component_names)
        return self.p[:, self.component_names.index(name)]

    def events_of(self, kind: str) -> list[dict]:
        """The events of one kind."""
        return [e for e in self.events if e.get("kind") == kind]

    # ------------------------------------------------------------------ persistence
    def _header(self) -> dict:
        return {
            "joint_names": self.joint_names,
            "active_joints": self.active_joints,
            "component_names": self.component_names,
            "active_components": self.active_components,
            "events": self.events,
            "meta": self.meta,
        }

    def save_npz(self, path: str | os.PathLike) -> Path:
        """Write all arrays and the names/events/meta (as JSON) to a compressed .npz, atomically."""
        path = Path(path)
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        arrays["mode"] = np.asarray(self.mode, dtype=str)
        arrays["header_json"] = np.array(json.dumps(self._header(), default=_json_default))
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)
        return path

    def save_csv(self, path: str | os.PathLike) -> Path:
        """Write one row per sample with named columns (units in the header), atomically."""
        path = Path(path)
        cols: list[tuple[str, np.ndarray]] = [("t_s", self.t)]
        if self.q.shape[1] == len(self.joint_names):
            cols += [(f"q_{n}", self.q[:, i]) for i, n in enumerate(self.joint_names)]
        else:  # continuous joints take two entries of q (cos, sin)
            cols += [(f"q{i}", self.q[:, i]) for i in range(self.q.shape[1])]
        cols += [(f"v_{n}", self.v[:, i]) for i, n in enumerate(self.joint_names)]
        cols += [(f"tau_{n}", self.tau[:, i]) for i, n in enumerate(self.active_joints)]
        cols += [(f"p_{n}", self.p[:, i]) for i, n in enumerate(self.component_names)]
        cols += [(f"xdes_{n}", self.x_des[:, i]) for i, n in enumerate(self.active_components)]
        cols += [(f"xddes_{n}", self.xd_des[:, i]) for i, n in enumerate(self.active_components)]
        cols += [(f"error_{n}", self.error[:, i]) for i, n in enumerate(self.active_components)]
        cols += [("measure", self.measure), ("brake", self.brake.astype(int))]
        if len(self.saturated) == len(self.t):
            cols.append(("saturated", self.saturated.astype(int)))
        if len(self.tau_applied) == len(self.t) and len(self.t):
            cols += [(f"tau_applied_{n}", self.tau_applied[:, i]) for i, n in enumerate(self.active_joints)]
        header = ",".join([c[0] for c in cols] + ["mode"])
        lines = ["# underactuated_os log: angles [rad], positions [m], torques [N m], time [s]", header]
        data = np.column_stack([c[1] for c in cols]) if cols else np.zeros((len(self.t), 0))
        for row, mode in zip(data, self.mode, strict=True):
            lines.append(",".join(f"{x:.17g}" for x in row) + f",{mode}")
        with atomic_path(path) as tmp:
            tmp.write_text("\n".join(lines) + "\n")
        return path

    def save(self, stem: str | os.PathLike) -> tuple[Path, Path]:
        """Write ``stem.npz`` and ``stem.csv``."""
        stem = Path(stem)
        return self.save_npz(stem.with_suffix(".npz")), self.save_csv(stem.with_suffix(".csv"))

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationLog:
        """Read a log written by :meth:`save_npz`.

        Raises:
            LogFileError: the file is missing, truncated, not an ``.npz`` or not a log (the reason is named).
        """
        try:
            with np.load(path, allow_pickle=False) as z:
                if "header_json" not in z.files or "t" not in z.files:
                    raise LogFileError(path, f"it holds {sorted(z.files)[:8]}, not a log's arrays and header")
                arrays = {k: z[k] for k in _ARRAYS if k in z.files}
                header = json.loads(str(z["header_json"]))
            arrays.setdefault("saturated", np.zeros(len(arrays["t"]), dtype=bool))  # written before it existed
            arrays.setdefault("tau_applied", np.zeros((0, arrays["tau"].shape[1])))  # the same
            return cls(**arrays, **header)
        except LogFileError:
            raise
        except (OSError, EOFError, ValueError, KeyError, TypeError, zipfile.BadZipFile) as e:
            reason = e.strerror if isinstance(e, OSError) and e.strerror else f"{type(e).__name__}: {e}"
            raise LogFileError(path, f"it cannot be read as a log ({reason}; truncated or not an .npz?)") from e


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise InvalidArgumentType("meta", o, f"a {type(o).__name__} is not JSON serializable",
                              "Keep log.meta to numbers, strings, lists and dicts.")
