__version__ = "0.1.0"

# numba freezes module-level constants (the field rows of fields.py, the node and accumulator slots and G of
# step/__init__.py, the EOS codes) into its cached kernels, and invalidates a cache entry only when the
# kernel's own file changes.  The default cache directory is therefore keyed by a hash of the files that hold
# those constants: change one, and every kernel compiles afresh instead of running with stale numbers.
# A NUMBA_CACHE_DIR set by the user is respected (then clear it after changing those files).
import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

if "NUMBA_CACHE_DIR" not in _os.environ:
    _here = _Path(__file__).parent
    _key = _hashlib.sha1(b"".join((_here / f).read_bytes() for f in
                                  ("fields.py", "step/__init__.py", "materials/eos.py", "deck.py"))).hexdigest()[:12]
    _os.environ["NUMBA_CACHE_DIR"] = str(_here / "__pycache__" / f"numba-{_key}")
    import sys as _sys
    if "numba" in _sys.modules:            # numba read its settings already
        from numba.core import config as _config
        _config.reload_config()
