"""FMU export: the electromechanical mechanism as an FMI 2.0 co-simulation FMU (pythonfmu).

:func:`build_mechanism_fmu` packs :mod:`swashplate.fmu.slave` (the slave: inputs angle command, load moment and
piezo force; outputs swash angle, motor current, nut force and stiffness) with the resolved parameters of a
config into one ``.fmu`` file, written atomically with the umask's mode. The FMU runs in any FMI 2.0
co-simulation importer whose Python has ``swashplate`` (and so numpy, scipy, numba) installed: pythonfmu packs
the script and its own loader, not the Python environment.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from importlib import resources
from pathlib import Path

from ..errors import ConfigError

__all__ = ["build_mechanism_fmu", "MODEL_IDENTIFIER", "slave_signals"]

#: The FMU's model identifier (also the script's module name inside the FMU).
MODEL_IDENTIFIER = "swashplate_mechanism"


def slave_signals() -> dict[str, tuple[tuple[str, str], ...]]:
    """The FMU's variables: {"inputs": ((name, description), ...), "outputs": (...)}."""
    from . import slave

    return {"inputs": slave.INPUTS, "outputs": slave.OUTPUTS}


def build_mechanism_fmu(out: str | os.PathLike, params) -> Path:
    """Build ``out`` (a ``.fmu`` file) for the mechanism with ``params`` (:class:`~swashplate.params.Parameters`).

    Raises ConfigError for an ``out`` that is not a ``.fmu`` file name or a missing ``pythonfmu``.
    """
    out = Path(out)
    if out.suffix != ".fmu":
        raise ConfigError(f"--out {out}: give a file name ending in .fmu (e.g. mechanism.fmu)")
    if out.is_dir():
        raise ConfigError(f"--out {out}: is a folder; give a file name ending in .fmu")
    try:
        from pythonfmu.builder import FmuBuilder
    except ImportError:  # pragma: no cover - a declared dependency
        raise ConfigError("FMU export needs pythonfmu: pip install pythonfmu") from None
    from ..io import atomic_write

    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".fmu-build-", dir=out.parent) as tmp:
        work = Path(tmp)
        script = work / f"{MODEL_IDENTIFIER}.py"
        script.write_text(resources.files(__package__).joinpath("slave.py").read_text(encoding="utf-8"),
                          encoding="utf-8")
        data = work / "parameters.json"
        data.write_text(json.dumps({"source": params.source, **params.as_dict()}, indent=1), encoding="utf-8")
        built = work / "built"
        saved_path, saved_module = list(sys.path), sys.modules.pop(MODEL_IDENTIFIER, None)
        try:
            FmuBuilder.build_FMU(script, dest=built / f"{MODEL_IDENTIFIER}.fmu", project_files=[data],
                                 needsExecutionTool="true")
        finally:
            sys.path[:] = saved_path
            sys.modules.pop(MODEL_IDENTIFIER, None)
            if saved_module is not None:
                sys.modules[MODEL_IDENTIFIER] = saved_module
        with atomic_write(out, "wb") as fh, open(built / f"{MODEL_IDENTIFIER}.fmu", "rb") as src:
            shutil.copyfileobj(src, fh)
    return out
