"""Files installed with the package: the default joint, the load histories and the scenes."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: The reconstructed default C7–T1 joint (MODEL.md §12), alpha = −22° and −35°, lb-in-s.
DEFAULT_JOINT = "c7t1_paper.json"
DEFAULT_JOINT_M35 = "c7t1_paper_m35.json"
#: The proposed Chapter V inputs (MODEL.md §13): a 200 ms ramp and a 40 ms ramp-and-hold.
LOADS_RAMP = "loads_ramp.csv"
LOADS_FAST = "loads_fast.csv"
#: The shipped MuJoCo scenes (``assets/`` in a clone, installed as package ``mjjoint.assets``).
SCENE_DEFAULT = "c7t1.xml"
#: The default cervical chain C2–T1 (docs/CHAIN.md §6): its description (the one copy) and its scene.
CHAIN_DEFAULT = "c2t1.json"
SCENE_CHAIN = "c2t1.xml"


def data_path(name: str) -> Path:
    """Path of a data file shipped in ``mjjoint/data``.

    Raises
    ------
    FileNotFoundError
        If no such file is shipped.
    """
    path = Path(str(resources.files("mjjoint") / "data" / name))
    if not path.is_file():
        raise FileNotFoundError(f"mjjoint ships no data file {name!r} (looked in {path.parent})")
    return path


def scene_path(name: str = SCENE_DEFAULT) -> Path:
    """Path of a shipped MJCF scene or chain description (``assets/`` of the source tree).

    ``assets/`` is installed as the data-only package ``mjjoint.assets``
    (pyproject.toml's ``package-dir``), so this works from a clone, an editable
    install and a regular install alike.

    Parameters
    ----------
    name : str
        File name, e.g. ``"c7t1.xml"`` (:data:`SCENE_DEFAULT`).

    Raises
    ------
    FileNotFoundError
        If no such scene is shipped (the message lists the scenes that are).
    """
    root = resources.files("mjjoint.assets")
    path = root / name
    if not path.is_file():
        shipped = sorted(p.name for p in root.iterdir() if p.name.endswith(".xml"))
        raise FileNotFoundError(f"mjjoint ships no scene {name!r} (shipped: {', '.join(shipped)})")
    return Path(str(path))


#: Folders of a clone that shipped names may be given under (``assets/head_neck.xml``, ``mjjoint/data/x.csv``).
_CLONE_FOLDERS = ("assets/", "mjjoint/data/", "mjjoint/assets/")


def shipped_file(name: str) -> Path | None:
    """The shipped file a user's ``name`` means, or None.

    ``name`` is a shipped data file's or scene's name (``c7t1_physiological.json``, ``head_neck.xml``), optionally
    under the folder it has in a clone (``assets/head_neck.xml``, ``mjjoint/data/loads_ramp.csv``); so the names the
    documentation shows work outside a clone too, as the files a sweep description names do.
    """
    text = str(name).replace("\\", "/")
    for folder in _CLONE_FOLDERS:
        if text.startswith(folder):
            text = text[len(folder):]
            break
    if not text or text.startswith(("/", ".")):
        return None
    for root in (resources.files("mjjoint") / "data", resources.files("mjjoint.assets")):
        path = root / text
        if path.is_file():
            return Path(str(path))
    return None
