"""The cached robot description: a command answers without running xacro.

Expanding the xacro sources costs most of a ``load_robot`` in a fresh process (about 0.8 s of a
command's 1.3 s); building the Pinocchio models from the expanded URDF text costs about 10 ms.
So the user's cache (:mod:`sixplusthree.diskcache`) keeps the checked URDF text and the parsed
closure sidecar (parsing the YAML sidecar costs another 60 ms), once per set of inputs. The
built models themselves are not stored: Pinocchio 4.1 serialises a model with mimic joints (the
prototype's gripper) through pickle, ``saveToBinary`` or ``saveToXML`` into one that compares
equal but crashes ``forwardKinematics``.

The key is a SHA-256 over everything the description is made of: the parameter set (the bytes
of its file and its full dataclass content, so a set changed in memory gets its own entry),
every xacro source, the source of the modules that build the description and the models, and
the version of Pinocchio. A changed input gives a new key; a stale entry is never read.
"""

from __future__ import annotations

from pathlib import Path

from .. import diskcache

KIND = "description"
FIELDS = {"urdf_text": str, "closure_data": dict}  # the entry's fields and their types

# the modules whose code shapes the cached description (their source is part of the key):
# geometry.py derives the per-leg frames the xacro model reads (description.urdf.per_leg_frames)
_BUILDERS = ("description/urdf.py", "model/loading.py", "model/cache.py", "geometry.py")


def model_key(params, xacro_main: Path) -> str:
    """SHA-256 (hex) of the inputs of the description of ``params`` (a RobotParameters)."""
    import pinocchio as pin

    parts: list[str | bytes] = [pin.__version__, repr(params)]
    if Path(params.source_path).is_file():  # xacro reads the parameter file itself
        parts.append(Path(params.source_path).read_bytes())
    for p in sorted(xacro_main.parent.glob("*.xacro")):
        parts += [p.name, p.read_bytes()]
    root = Path(__file__).resolve().parents[1]
    for rel in _BUILDERS:
        parts += [rel, (root / rel).read_bytes()]
    return diskcache.digest(*parts)


def read(key: str) -> dict | None:
    """The cached entry of ``key`` (a dict of :data:`FIELDS`), or None."""
    entry = diskcache.read(KIND, key)
    if not isinstance(entry, dict) or not all(isinstance(entry.get(k), t) for k, t in FIELDS.items()):
        return None
    return {k: entry[k] for k in FIELDS}


def write(key: str, entry: dict) -> None:
    """Store ``entry`` (the fields of :data:`FIELDS`) under ``key``."""
    diskcache.write(KIND, key, {k: entry[k] for k in FIELDS})
