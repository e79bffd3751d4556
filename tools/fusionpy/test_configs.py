"""The test configurations' sizes from test_configs.json, the file the C++ tests read too
(tests/support/tiny_config.hpp), so that "tiny" is one configuration in both languages.

    sizes("tiny") -> {"laser_length": 301, "laser_convs": ((8, 3, 1, 1, 0), ...), ...}

Lists become tuples (ModelConfig's fields are tuples). Standard library only.
"""
import json
import os

PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "test_configs.json")


def _tuples(v):
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def sizes(name: str) -> dict:
    """The fields of configuration `name` that differ from the paper's."""
    with open(PATH) as fh:
        configs = json.load(fh)
    if name not in configs or name == "about":
        names = sorted(k for k in configs if k != "about")
        raise KeyError(f"{PATH}: configuration {name!r}: expected one of {names}")
    return {k: _tuples(v) for k, v in configs[name].items()}
