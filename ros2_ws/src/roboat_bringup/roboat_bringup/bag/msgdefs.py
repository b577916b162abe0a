"""Full ``ros2msg`` schema text of a message type, as rosbag2 writes it into MCAP.

The text is the type's own ``.msg`` followed, for every nested type (depth first, each once), by a
line of 80 ``=``, ``MSG: pkg/Type`` and that type's ``.msg`` - the format Foxglove, rosbags and
rosbag2 read. Definitions come from ``share/<pkg>/msg/<Type>.msg`` under ``AMENT_PREFIX_PATH``;
a type no installed package defines (``tf2_msgs``, which has no wheel, for the bag's ``/tf``)
from rosbags' ROS 2 Jazzy type store, whose text of it has the fields without the comments.
"""

from __future__ import annotations

import os
import re
from functools import lru_cache
from pathlib import Path

PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
}
_SEPARATOR = "=" * 80


class MessageDefinitionError(LookupError):
    pass


def _share_dirs() -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [Path(p) / "share" for p in prefixes]


@lru_cache(maxsize=None)
def msg_text(msg_type: str) -> str:
    """The ``.msg`` text of ``pkg/msg/Type`` (or ``pkg/Type``)."""
    pkg, name = _split(msg_type)
    for share in _share_dirs():
        path = share / pkg / "msg" / f"{name}.msg"
        if path.exists():
            return path.read_text()
    text = _typestore_text(f"{pkg}/msg/{name}")
    if text is not None:
        return text
    raise MessageDefinitionError(f"no definition of {msg_type} under AMENT_PREFIX_PATH")


def _typestore_text(msg_type: str) -> str | None:
    """The type's own ``.msg`` fields as rosbags' Jazzy type store knows them, or None."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    if msg_type not in store.fielddefs:
        return None
    full, _digest = store.generate_msgdef(msg_type, ros_version=2)
    return full.split(_SEPARATOR, 1)[0].rstrip("\n") + "\n"


def _split(msg_type: str) -> tuple[str, str]:
    parts = msg_type.split("/")
    if len(parts) == 3:
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise MessageDefinitionError(f"not a message type: {msg_type!r}")


def field_types(text: str, package: str) -> list[str]:
    """Nested message types (``pkg/Type``) referenced by the fields of a ``.msg`` text."""
    found = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        type_token = line.split()[0]
        if "=" in line.split(None, 1)[-1] and line.split()[1].split("=")[0].isupper():
            continue  # constant: TYPE NAME=value
        base = re.sub(r"\[.*\]$", "", type_token)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES:
            continue
        found.append(base if "/" in base else f"{package}/{base}")
    return found


@lru_cache(maxsize=None)
def schema_text(msg_type: str) -> str:
    pkg, name = _split(msg_type)
    main = msg_text(msg_type)
    seen: dict[str, str] = {}

    def visit(text: str, package: str) -> None:
        for dep in field_types(text, package):
            dep_pkg, dep_name = _split(dep)
            key = f"{dep_pkg}/{dep_name}"
            if key in seen:
                continue
            dep_text = msg_text(key)
            seen[key] = dep_text
            visit(dep_text, dep_pkg)

    visit(main, pkg)
    parts = [main.rstrip("\n")]
    for key, text in seen.items():
        parts.append(f"{_SEPARATOR}\nMSG: {key}\n{text.rstrip(chr(10))}")
    return "\n".join(parts) + "\n"
