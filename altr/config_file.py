"""Reading a configuration JSON file (`--config`) for any of the config dataclasses
(pre-training, agents, speaker): one place for the errors that name the file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def read_config_object(path: str | Path) -> dict[str, Any]:
    """The JSON object in `path`; a missing file, malformed JSON or a non-object is an error
    that names the file. The caller checks the keys (its own `from_dict`)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: config file not found") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: malformed JSON ({err})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a config must be a JSON object")
    return data
