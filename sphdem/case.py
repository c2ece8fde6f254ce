"""Case files: one Python file per case, with

  PARAMS = {"name": (default, "meaning and unit"), ...}   every --set key
  def build(params) -> Scene
  def evaluate(run) -> dict          (optional: figures of merit against the reference)

and the typed `--set name=value` overrides."""
import importlib.util
import os

from .geometry import SceneError


def load_case(path):
    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise SceneError(f"case file {path!r} does not exist")
    name = os.path.splitext(os.path.basename(path))[0]
    spec = importlib.util.spec_from_file_location(f"sphdem_case_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    if not hasattr(mod, "build") or not hasattr(mod, "PARAMS"):
        raise SceneError(f"case file {path}: it must define PARAMS (dict) and build(params)")
    mod.CASE_NAME = name
    mod.CASE_PATH = path
    return mod


def defaults(params_spec):
    return {k: (v[0] if isinstance(v, tuple) else v) for k, v in params_spec.items()}


def _convert(key, text, default):
    if isinstance(default, bool):
        low = text.strip().lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise SceneError(f"--set {key}={text}: expected a boolean (true or false; default "
                         f"{default!r})")
    try:
        if isinstance(default, int):
            return int(text)
        if isinstance(default, float):
            return float(text)
    except ValueError:
        kind = "an integer" if isinstance(default, int) else "a float"
        raise SceneError(f"--set {key}={text}: expected {kind} (default {default!r})") from None
    return text


def apply_overrides(params_spec, sets, base=None):
    """`sets`: list of 'key=value' strings (or a dict). Unknown keys are an error. `base`
    (a restart's parameters) over the defaults: a parameter the case gained since the
    checkpoint takes its default (which keeps the former behaviour)."""
    known = defaults(params_spec)
    values = dict(known)
    if base is not None:
        values.update(base)
    items = sets.items() if isinstance(sets, dict) else [_split(s) for s in (sets or [])]
    for key, text in items:
        if key not in known:
            raise SceneError(f"--set {key}: unknown parameter; this case takes "
                             f"{', '.join(sorted(known))}")
        values[key] = text if not isinstance(text, str) else _convert(key, text, known[key])
    return values


def _split(s):
    if "=" not in s:
        raise SceneError(f"--set {s!r}: write it as name=value")
    k, v = s.split("=", 1)
    return k.strip(), v.strip()
