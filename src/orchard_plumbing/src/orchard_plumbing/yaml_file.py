"""YAML files the workspace reads itself (configs, camera_info, ground truth), checked before and
while PyYAML parses them: a file that is missing, not a regular file, too large, not UTF-8 text,
not YAML, nested past what the parser can hold, or not a mapping where one is needed is refused
with a YamlFileError naming the file and the reason. ROS-free.
"""
import os

MAX_BYTES = 16 * 1024 * 1024   # a config or camera_info is a few kB; more is not one


class YamlFileError(ValueError):
    """A YAML file refused; str() names the file and the reason."""


def read_yaml(path, mapping=True, max_bytes=MAX_BYTES):
    """The document of the YAML file at path (an empty file gives {} when mapping, else None).
    mapping: the top level must be a mapping (a dict)."""
    import yaml

    def refuse(why):
        return YamlFileError("%s: %s" % (path, why))
    try:
        size = os.stat(path).st_size
    except OSError as exc:
        raise refuse("cannot read it (%s)" % (exc.strerror or exc)) from None
    if not os.path.isfile(path):
        raise refuse("not a regular file")
    if size > max_bytes:
        raise refuse("%d bytes, more than a YAML file of this kind holds (%d)" % (size, max_bytes))
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise refuse("not UTF-8 text (byte %d)" % exc.start) from None
    except OSError as exc:
        raise refuse("cannot read it (%s)" % (exc.strerror or exc)) from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise refuse("not valid YAML: %s" % " ".join(str(exc).split())) from None
    except RecursionError:
        raise refuse("nested too deep to parse") from None
    if doc is None and mapping:
        return {}
    if mapping and not isinstance(doc, dict):
        raise refuse("holds a %s, not a mapping of keys to values" % type(doc).__name__)
    return doc
