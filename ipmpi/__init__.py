__version__ = "0.1.0"

# numba freezes module-level constants (the field rows of fields.py, the node and accumulator slots and G of
# step/__init__.py, the EOS codes) and inlined helpers from other modules into its cached kernels, and
# invalidates a cache entry only when the kernel's own file changes.  The default cache directory is
# therefore keyed by a hash of every source file of the package: change any, and the kernels compile afresh
# instead of running with stale numbers.  A NUMBA_CACHE_DIR set by the user is respected (then clear it
# after changing the sources).
import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

if "NUMBA_CACHE_DIR" not in _os.environ:
    _here = _Path(__file__).parent
    _hash = _hashlib.sha1()
    for _f in sorted(_here.rglob("*.py")):
        _hash.update(_f.relative_to(_here).as_posix().encode() + b"\0" + _f.read_bytes())
    _name = f"numba-{_hash.hexdigest()[:12]}"
    _dir = _here / "__pycache__" / _name           # beside the package, as numba's own default
    try:
        _dir.mkdir(parents=True, exist_ok=True)
        if not _os.access(_dir, _os.W_OK):
            raise OSError
    except OSError:                                 # a read-only installation: the user's cache
        _dir = _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache") / "ipmpi" / _name
    _os.environ["NUMBA_CACHE_DIR"] = str(_dir)
    import sys as _sys
    if "numba" in _sys.modules:            # numba read its settings already
        from numba.core import config as _config
        _config.reload_config()
