"""Write ``stigmergy/ziggurat.npz``: numpy's tables of its normal ziggurat.

numpy draws ``standard_normal`` with a 256-layer ziggurat on 64-bit outputs whose
tables live in its C sources (``numpy/random/src/distributions/ziggurat_constants.h``),
not in its Python API. numba ships the same numbers (``numba.np.random._constants``,
a private module); this script copies them once into a data file of the project, so
that nothing imports a private module at run time::

    python tools/ziggurat_tables.py

``tests/stigmergy/test_draws.py`` holds the tables to numpy: millions of compiled draws
equal ``Generator.standard_normal``'s, value for value, which would fail for a wrong
entry of any layer that the draws reach.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba.np.random import _constants as numpy_tables

TARGET = Path(__file__).resolve().parents[1] / "stigmergy" / "ziggurat.npz"


def main() -> None:
    np.savez(
        TARGET,
        ki=np.asarray(numpy_tables.ki_double, dtype=np.uint64),
        wi=np.asarray(numpy_tables.wi_double, dtype=np.float64),
        fi=np.asarray(numpy_tables.fi_double, dtype=np.float64),
        r=np.float64(numpy_tables.ziggurat_nor_r),
        inv_r=np.float64(numpy_tables.ziggurat_nor_inv_r),
    )
    print(f"wrote {TARGET}")


if __name__ == "__main__":
    main()
