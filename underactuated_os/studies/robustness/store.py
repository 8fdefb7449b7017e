"""Result storage of a resumable campaign: a directory with a manifest and one JSON file per finished chunk.

The campaign is identified by the sha256 of its description (:func:`campaign_fingerprint`); a :class:`ResultStore`
writes the manifest once, refuses a directory that holds another campaign (:class:`CampaignMismatch`), saves each
finished chunk atomically and reads the finished runs back when a campaign starts again.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ...exceptions import CampaignError, CampaignMismatch
from ...io import atomic_write_text, remove_stale_temporaries

__all__ = ["FORMAT_VERSION", "ResultStore", "campaign_fingerprint"]

FORMAT_VERSION = 2
"""Version of the on-disk result format (part of the campaign fingerprint).

2: the campaign's robot is described by its name and :meth:`Robot.fingerprint
<underactuated_os.model.robot.Robot.fingerprint>` (1 listed its inertias, armature, damping and gravity)."""


def campaign_fingerprint(spec: dict) -> str:
    """The sha256 (hex) of a campaign's description (a JSON-able dict, keys sorted)."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


class ResultStore:
    """A results directory: ``manifest.json`` and one ``chunk-XXXXXX.json`` per finished chunk.

    The stale temporaries of a killed campaign's writes (:func:`~underactuated_os.io.remove_stale_temporaries`)
    are removed when the store opens; each chunk's own write then skips that scan.

    Args:
        path: the directory (created when missing).
        spec: the campaign's description; its fingerprint must match the manifest's when there is one.

    Raises:
        CampaignError: the manifest cannot be read.
        CampaignMismatch: the directory holds another campaign.
    """

    def __init__(self, path: str | os.PathLike, spec: dict):
        self.path = Path(path)
        self.fingerprint = campaign_fingerprint(spec)
        self.path.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(self.path)  # of chunks a killed campaign was writing
        manifest = self.path / "manifest.json"
        if manifest.exists():
            try:
                found = json.loads(manifest.read_text())["fingerprint"]
            except (OSError, ValueError, KeyError) as e:
                raise CampaignError(f"cannot read {manifest}: {e}") from e
            if found != self.fingerprint:
                raise CampaignMismatch(self.path, self.fingerprint, found)
        else:
            atomic_write_text(manifest, json.dumps({"fingerprint": self.fingerprint, "format": FORMAT_VERSION,
                                                    "campaign": spec}, indent=1) + "\n")

    def load(self) -> tuple[dict[int, dict], dict[int, float]]:
        """The finished runs: ``(records, seconds)``, both by run index. Raises :class:`CampaignError`."""
        records: dict[int, dict] = {}
        seconds: dict[int, float] = {}
        for f in sorted(self.path.glob("chunk-*.json")):
            try:
                data = json.loads(f.read_text())
            except (OSError, ValueError) as e:
                raise CampaignError(f"cannot read the finished chunk {f}: {e}") from e
            if data.get("fingerprint") != self.fingerprint:
                raise CampaignMismatch(self.path, self.fingerprint, str(data.get("fingerprint")))
            for rec, s in zip(data["records"], data["seconds"], strict=True):
                if rec["index"] in records:
                    raise CampaignError(f"run {rec['index']} appears twice in {self.path}")
                records[rec["index"]] = rec
                seconds[rec["index"]] = s
        return records, seconds

    def save(self, result: dict) -> Path:
        """Write a finished chunk (a :func:`~underactuated_os.studies.robustness.runner.run_chunk` result)."""
        first = min(r["index"] for r in result["records"])
        path = self.path / f"chunk-{first:06d}.json"
        atomic_write_text(path, json.dumps({"fingerprint": self.fingerprint, **result}) + "\n", clean_stale=False)
        return path
